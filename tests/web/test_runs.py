"""The store's runs and robots (GET /api/runs, /api/robots), past runs read with ``?run=``,
and the history's next-page cursor (``Link`` rel="next", ``X-Next-Cursor``)."""

from __future__ import annotations

from typing import Any

import pytest

pytestmark = pytest.mark.anyio


async def step(service: Any, times: int = 1) -> None:
    for _ in range(times):
        assert (await service.client.post(service.url("step"), json={})).status_code == 200


async def test_history_when_more_ticks_follow_then_link_and_cursor_to_next_page(
    service: Any,
) -> None:
    await step(service, 5)
    seen: list[int] = []
    url: str | None = service.url("get_history") + "?after=0&limit=2"
    cursors: list[str | None] = []
    while url is not None:
        response = await service.client.get(url)
        assert response.status_code == 200
        seen += [item["tick"] for item in response.json()]
        cursors.append(response.headers.get("X-Next-Cursor"))
        link = response.links.get("next")
        url = None if link is None else link["url"]
    assert seen == [1, 2, 3, 4, 5]
    assert cursors == ["2", "4", None]  # the last page (tick 5) has no next page


async def test_history_when_page_reaches_the_newest_tick_then_no_next_link(service: Any) -> None:
    await step(service, 2)
    response = await service.client.get(service.url("get_history"), params={"limit": 2})
    assert [item["tick"] for item in response.json()] == [1, 2]
    assert "Link" not in response.headers and "X-Next-Cursor" not in response.headers


async def test_runs_when_reset_then_both_listed_newest_first_and_old_one_readable(
    service: Any,
) -> None:
    await step(service, 4)
    old = (await service.client.get(service.url("get_runner"))).json()
    old_goals = (await service.client.get(service.url("list_goals"))).json()
    await service.client.post(service.url("reset"), json={"scenario": old["scenario"], "seed": 9})
    await step(service, 1)
    runs = (await service.client.get(service.url("list_runs"))).json()
    assert [(r["id"], r["seed"], r["current"]) for r in runs] == [
        (old["run_id"] + 1, 9, True),
        (old["run_id"], old["seed"], False),
    ]
    assert (runs[1]["robot"], runs[1]["first_tick"], runs[1]["last_tick"], runs[1]["ticks"]) == (
        "default",
        1,
        4,
        4,
    )
    params = {"run": old["run_id"]}
    assert (await service.client.get(service.url("list_goals"), params=params)).json() == old_goals
    history = (await service.client.get(service.url("get_history"), params=params)).json()
    assert [item["tick"] for item in history] == [1, 2, 3, 4]
    window = (await service.client.get(service.url("get_history_window"), params=params)).json()
    assert window["ticks"] == [1, 2, 3, 4]
    tags = (await service.client.get(service.url("list_tags"), params=params)).json()
    assert [t["object"] for t in tags if t["accepted"]] == ["Kitchen"]
    csv = (await service.client.get(service.url("get_history_csv"), params=params)).text
    assert len(csv.splitlines()) == 5
    current = (await service.client.get(service.url("get_history"))).json()
    assert [item["tick"] for item in current] == [1]


async def test_run_param_when_run_unknown_then_404_naming_it(service: Any) -> None:
    response = await service.client.get(service.url("list_goals"), params={"run": 999})
    assert response.status_code == 404
    assert "no run with id 999" in response.json()["detail"]


async def test_runs_when_paged_then_link_to_older_runs(service: Any) -> None:
    for seed in (1, 2):
        status = (await service.client.get(service.url("get_runner"))).json()
        await service.client.post(
            service.url("reset"), json={"scenario": status["scenario"], "seed": seed}
        )
    first = await service.client.get(service.url("list_runs"), params={"limit": 2})
    assert [r["seed"] for r in first.json()] == [2, 1]
    second = await service.client.get(first.links["next"]["url"])
    assert [r["seed"] for r in second.json()] == [0]
    assert "next" not in second.links


async def test_robots_when_listed_then_this_service_robot_is_current(
    start_service: Any, make_settings: Any
) -> None:
    async with start_service(make_settings(robot="kitchen-1")) as service:
        robots = (await service.client.get(service.url("list_robots"))).json()
        status = (await service.client.get(service.url("get_runner"))).json()
    assert robots == [{"name": "kitchen-1", "runs": 1, "current": True}]
    assert status["robot"] == "kitchen-1"


async def test_robots_when_two_share_a_store_then_each_continues_its_own_run(
    start_service: Any, make_settings: Any
) -> None:
    async with start_service(make_settings(robot="a", seed=1)) as a:
        await step(a, 2)
    async with start_service(make_settings(robot="b", seed=2)) as b:
        await step(b, 1)
        robots = (await b.client.get(b.url("list_robots"))).json()
        runs = (await b.client.get(b.url("list_runs"), params={"robot": "a"})).json()
    assert robots == [
        {"name": "a", "runs": 1, "current": False},
        {"name": "b", "runs": 1, "current": True},
    ]
    assert [(r["robot"], r["last_tick"], r["current"]) for r in runs] == [("a", 2, False)]
    async with start_service(make_settings(robot="a", seed=1)) as a:
        status = (await a.client.get(a.url("get_runner"))).json()
    assert (status["run_id"], status["tick"]) == (runs[0]["id"], 2)


@pytest.mark.parametrize("robot", ["", "-x", "a b", "x" * 65, "ümlaut"])
def test_settings_when_robot_name_invalid_then_refused(make_settings: Any, robot: str) -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="robot"):
        make_settings(robot=robot)
