"""Goal life cycle (409s), approve with a motivation, versions with ETag / If-Match (412).

Against the real app, a real SQLite file and the scripted agent (Bake Cake is discovered
at tick 3 and completed at tick 6 while it is active).
"""

from __future__ import annotations

from typing import Any

import pytest

pytestmark = pytest.mark.anyio


async def step(service: Any, times: int = 1) -> None:
    for _ in range(times):
        assert (await service.client.post(service.url("step"), json={})).status_code == 200


async def cake(service: Any) -> dict[str, Any]:
    goals = (await service.client.get(service.url("list_goals"))).json()
    return next(g for g in goals if g["name"] == "Bake Cake")


async def test_cancel_when_goal_completed_then_409_and_unchanged(service: Any) -> None:
    await step(service, 6)
    goal = await cake(service)
    assert goal["status"] == "completed"
    response = await service.client.post(service.url("cancel_goal", goal_id=goal["id"]), json={})
    assert response.status_code == 409
    assert "new or active" in response.json()["detail"]
    assert (await cake(service))["status"] == "completed"


async def test_cancel_twice_then_second_is_409(service: Any) -> None:
    await step(service, 3)
    goal = await cake(service)
    url = service.url("cancel_goal", goal_id=goal["id"])
    assert (await service.client.post(url, json={})).status_code == 200
    assert (await service.client.post(url, json={})).status_code == 409


async def test_restart_when_goal_active_then_409(service: Any) -> None:
    await step(service, 3)
    goal = await cake(service)
    response = await service.client.post(service.url("restart_goal", goal_id=goal["id"]), json={})
    assert response.status_code == 409
    assert (await cake(service))["status"] == "active"


async def test_restart_when_goal_waits_for_approval_then_409_no_bypass(
    start_service: Any, make_settings: Any
) -> None:
    async with start_service(make_settings(require_approval=True)) as service:
        await step(service, 3)
        goal = await cake(service)
        assert goal["status"] == "new"
        response = await service.client.post(
            service.url("restart_goal", goal_id=goal["id"]), json={}
        )
        assert response.status_code == 409
        assert (await cake(service))["status"] == "new"


async def test_restart_when_goal_cancelled_then_active(service: Any) -> None:
    await step(service, 3)
    goal = await cake(service)
    await service.client.post(service.url("cancel_goal", goal_id=goal["id"]), json={})
    response = await service.client.post(service.url("restart_goal", goal_id=goal["id"]), json={})
    assert response.status_code == 200
    assert response.json()["status"] == "active"


async def test_approve_when_motivation_given_then_goal_takes_it(
    start_service: Any, make_settings: Any
) -> None:
    async with start_service(make_settings(require_approval=True)) as service:
        await step(service, 3)
        goal = await cake(service)
        response = await service.client.post(
            service.url("approve_goal", goal_id=goal["id"]), json={"motivation": 0.4}
        )
        assert response.status_code == 200
        assert (response.json()["status"], response.json()["motivation"]) == ("active", 0.4)
        assert (await cake(service))["motivation"] == 0.4


@pytest.mark.parametrize(
    "body", [{"motivation": True}, {"motivation": "0.5"}, {"motivation": 1.5}, {"other": 1}]
)
async def test_approve_when_motivation_not_a_number_in_range_then_422(
    start_service: Any, make_settings: Any, body: dict[str, Any]
) -> None:
    async with start_service(make_settings(require_approval=True)) as service:
        await step(service, 3)
        goal = await cake(service)
        response = await service.client.post(
            service.url("approve_goal", goal_id=goal["id"]), json=body
        )
        assert response.status_code == 422
        assert (await cake(service))["status"] == "new"


@pytest.mark.parametrize("body", [{"motivation": True}, {"motivation": "0.5"}])
async def test_patch_when_motivation_not_strict_number_then_422(
    service: Any, body: dict[str, Any]
) -> None:
    await step(service, 3)
    goal = await cake(service)
    response = await service.client.patch(service.url("update_goal", goal_id=goal["id"]), json=body)
    assert response.status_code == 422


async def test_goals_carry_version_and_etag_that_change_with_every_change(service: Any) -> None:
    await step(service, 3)
    listed = await service.client.get(service.url("list_goals"))
    first_etag = listed.headers["ETag"]
    goal = await cake(service)
    one = await service.client.get(service.url("get_goal", goal_id=goal["id"]))
    assert one.headers["ETag"] == f'"{goal["version"]}"'
    response = await service.client.patch(
        service.url("update_goal", goal_id=goal["id"]), json={"motivation": 0.5}
    )
    assert response.json()["version"] == goal["version"] + 1
    assert response.headers["ETag"] == f'"{goal["version"] + 1}"'
    assert (await service.client.get(service.url("list_goals"))).headers["ETag"] != first_etag


async def test_if_match_when_stale_then_412_with_current_goal_and_nothing_changed(
    service: Any,
) -> None:
    await step(service, 3)
    goal = await cake(service)
    seen = f'"{goal["version"]}"'
    url = service.url("update_goal", goal_id=goal["id"])
    # another client changes it first
    first = await service.client.patch(url, json={"motivation": 0.7}, headers={"If-Match": seen})
    assert first.status_code == 200
    stale = await service.client.patch(url, json={"motivation": 0.2}, headers={"If-Match": seen})
    assert stale.status_code == 412
    assert stale.headers["content-type"] == "application/problem+json"
    assert stale.json()["type"] == "/problems/stale-goal"
    current = stale.json()["goal"]
    assert (current["motivation"], current["version"]) == (0.7, goal["version"] + 1)
    assert stale.headers["ETag"] == f'"{goal["version"] + 1}"'
    assert (await cake(service))["motivation"] == 0.7
    for command in ("cancel_goal", "restart_goal"):
        response = await service.client.post(
            service.url(command, goal_id=goal["id"]), headers={"If-Match": seen}, json={}
        )
        assert response.status_code == 412
    garbage = await service.client.patch(
        url, json={"motivation": 0.2}, headers={"If-Match": '"abc"'}
    )
    assert garbage.status_code == 412


async def test_if_match_when_current_or_star_then_change_applies(service: Any) -> None:
    await step(service, 3)
    goal = await cake(service)
    url = service.url("update_goal", goal_id=goal["id"])
    ok = await service.client.patch(
        url, json={"motivation": 0.6}, headers={"If-Match": f'"{goal["version"]}"'}
    )
    assert ok.status_code == 200
    star = await service.client.patch(url, json={"motivation": 0.3}, headers={"If-Match": "*"})
    assert star.status_code == 200
    assert (await cake(service))["motivation"] == 0.3
