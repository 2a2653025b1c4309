"""Stopping the service and starting it again on the same database continues the run."""

from __future__ import annotations

from typing import Any

import pytest

pytestmark = pytest.mark.anyio


async def step(service: Any, times: int = 1) -> None:
    for _ in range(times):
        assert (await service.client.post(service.url("step"), json={})).status_code == 200


async def goals_by_name(service: Any) -> dict[str, dict[str, Any]]:
    return {g["name"]: g for g in (await service.client.get(service.url("list_goals"))).json()}


async def test_restart_when_service_restarted_then_learned_goals_motivations_and_tick_continue(
    start_service: Any, make_settings: Any
) -> None:
    settings = make_settings()
    async with start_service(settings) as service:
        await step(service, 3)
        cake = (await goals_by_name(service))["Bake Cake"]
        await service.client.patch(
            service.url("update_goal", goal_id=cake["id"]), json={"motivation": 0.3}
        )
        await step(service)
        before = (await service.client.get(service.url("get_runner"))).json()
        behaviours_before = (await service.client.get(service.url("list_behaviours"))).json()
    assert before["tick"] == 4

    async with start_service(settings) as service:
        assert service.agents.restored == 1
        after = (await service.client.get(service.url("get_runner"))).json()
        assert (after["run_id"], after["tick"]) == (before["run_id"], 4)
        goals = await goals_by_name(service)
        assert goals["Bake Cake"] == {**cake, "motivation": 0.3, "version": cake["version"] + 1}
        assert (
            await service.client.get(service.url("list_behaviours"))
        ).json() == behaviours_before
        await step(service)
        history = (await service.client.get(service.url("get_history"))).json()
    assert [item["tick"] for item in history] == [1, 2, 3, 4, 5]
    # the agent continued from its snapshot: one cell further east, not from the start
    assert history[-1]["position"] == [5, 0]


async def test_restart_when_motivation_changed_just_before_stop_then_kept(
    start_service: Any, make_settings: Any
) -> None:
    settings = make_settings()
    async with start_service(settings) as service:
        explore = (await goals_by_name(service))["Explore"]
        await service.client.patch(
            service.url("update_goal", goal_id=explore["id"]), json={"motivation": 0.45}
        )
    async with start_service(settings) as service:
        assert (await goals_by_name(service))["Explore"]["motivation"] == 0.45


async def test_restart_when_another_seed_is_given_then_new_run(
    start_service: Any, make_settings: Any
) -> None:
    async with start_service(make_settings()) as service:
        await step(service, 2)
        first = (await service.client.get(service.url("get_runner"))).json()
    async with start_service(make_settings(seed=9)) as service:
        status = (await service.client.get(service.url("get_runner"))).json()
        assert service.agents.restored == 0
    assert (status["run_id"], status["tick"], status["seed"]) == (first["run_id"] + 1, 0, 9)


async def test_restart_when_snapshot_cannot_be_restored_then_new_run_and_error_counted(
    start_service: Any, make_settings: Any, scripted_agents: Any
) -> None:
    class Broken(scripted_agents):  # type: ignore[misc,valid-type]
        def restore(self, spec: Any, snapshot: dict[str, Any]) -> Any:
            raise ValueError("snapshot from an older version")

    async with start_service(make_settings()) as service:
        await step(service, 2)
    async with start_service(make_settings(), Broken()) as service:
        status = (await service.client.get(service.url("get_runner"))).json()
        health = (await service.client.get(service.url("healthz"))).json()
    assert status["tick"] == 0
    assert health["error_count"] == 1
    assert "older version" in health["last_error"]
