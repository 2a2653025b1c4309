"""The REST API against the real app, a real SQLite file and the scripted agent."""

from __future__ import annotations

import csv
import io
from typing import Any

import pytest

pytestmark = pytest.mark.anyio


async def step(service: Any, times: int = 1) -> dict[str, Any]:
    body: dict[str, Any] = {}
    for _ in range(times):
        response = await service.client.post(service.url("step"), json={})
        assert response.status_code == 200, response.text
        body = response.json()
    return body


async def goal_id(service: Any, name: str) -> int:
    goals = (await service.client.get(service.url("list_goals"))).json()
    return next(g["id"] for g in goals if g["name"] == name)


async def test_goals_when_service_starts_then_initial_goal_listed(service: Any) -> None:
    response = await service.client.get(service.url("list_goals"))
    assert response.status_code == 200
    assert [(g["name"], g["motivation"], g["status"], g["source"]) for g in response.json()] == [
        ("Explore", 1.0, "active", None)
    ]


async def test_goals_when_tag_read_then_new_goal_with_source_tag(service: Any) -> None:
    await step(service, 3)
    goals = (await service.client.get(service.url("list_goals"))).json()
    assert [(g["name"], g["status"], g["source"]) for g in goals] == [
        ("Explore", "active", None),
        ("Bake Cake", "active", "Kitchen"),
    ]


async def test_patch_goal_when_motivation_valid_then_stored_and_returned(service: Any) -> None:
    await step(service, 3)
    cake = await goal_id(service, "Bake Cake")
    response = await service.client.patch(
        service.url("update_goal", goal_id=cake), json={"motivation": 0.25}
    )
    assert response.status_code == 200
    assert response.json()["motivation"] == 0.25
    goals = (await service.client.get(service.url("list_goals"))).json()
    assert next(g for g in goals if g["id"] == cake)["motivation"] == 0.25


@pytest.mark.parametrize(
    "body",
    [{"motivation": 1.5}, {"motivation": -0.1}, {"motivation": "high"}, {}, {"motivaton": 0.5}],
)
async def test_patch_goal_when_motivation_invalid_then_422_naming_field(
    service: Any, body: dict[str, Any]
) -> None:
    explore = await goal_id(service, "Explore")
    response = await service.client.patch(service.url("update_goal", goal_id=explore), json=body)
    assert response.status_code == 422
    problem = response.json()
    assert response.headers["content-type"] == "application/problem+json"
    fields = [error["field"] for error in problem["errors"]]
    assert any(field in ("motivation", "motivaton") for field in fields), fields
    assert isinstance(problem["detail"], str) and problem["detail"].startswith(fields[0] + ": ")


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
async def test_patch_goal_when_motivation_not_finite_then_422(service: Any, literal: str) -> None:
    explore = await goal_id(service, "Explore")
    response = await service.client.patch(
        service.url("update_goal", goal_id=explore),
        content='{"motivation": ' + literal + "}",
        headers={"content-type": "application/json"},
    )
    assert response.status_code == 422
    error = response.json()["errors"][0]
    assert (error["location"], error["field"]) == ("body", "motivation")


@pytest.mark.parametrize("command", ["approve_goal", "cancel_goal", "restart_goal"])
async def test_goal_commands_when_id_unknown_then_404(service: Any, command: str) -> None:
    response = await service.client.post(service.url(command, goal_id=999), json={})
    assert response.status_code == 404
    assert "999" in response.json()["detail"]


async def test_patch_goal_when_id_unknown_then_404(service: Any) -> None:
    response = await service.client.patch(
        service.url("update_goal", goal_id=999), json={"motivation": 0.5}
    )
    assert response.status_code == 404


async def test_cancel_when_goal_cancelled_then_behaviours_leave_network_and_motivation_returns_them(
    service: Any,
) -> None:
    await step(service, 3)
    cake = await goal_id(service, "Bake Cake")
    response = await service.client.post(service.url("cancel_goal", goal_id=cake), json={})
    assert response.json()["status"] == "cancelled"
    behaviours = (await service.client.get(service.url("list_behaviours"))).json()
    assert {b["name"]: b["in_network"] for b in behaviours} == {
        "Move to Unexplored": True,
        "Bake": False,
    }
    response = await service.client.patch(
        service.url("update_goal", goal_id=cake), json={"motivation": 0.5}
    )
    assert response.json()["status"] == "active"
    behaviours = (await service.client.get(service.url("list_behaviours"))).json()
    assert {b["name"]: b["in_network"] for b in behaviours}["Bake"] is True


async def test_restart_when_goal_completed_then_active_again(service: Any) -> None:
    await step(service, 6)
    cake = await goal_id(service, "Bake Cake")
    goals = (await service.client.get(service.url("list_goals"))).json()
    assert next(g for g in goals if g["id"] == cake)["status"] == "completed"
    response = await service.client.post(service.url("restart_goal", goal_id=cake), json={})
    assert response.status_code == 200
    assert response.json()["status"] == "active"


async def test_approve_when_goal_not_new_then_409_with_reason(service: Any) -> None:
    explore = await goal_id(service, "Explore")
    response = await service.client.post(service.url("approve_goal", goal_id=explore), json={})
    assert response.status_code == 409
    assert "not new" in response.json()["detail"]


async def test_approve_when_approval_required_then_new_goal_becomes_active(
    start_service: Any, make_settings: Any
) -> None:
    async with start_service(make_settings(require_approval=True)) as service:
        await step(service, 3)
        cake = await goal_id(service, "Bake Cake")
        goals = (await service.client.get(service.url("list_goals"))).json()
        assert next(g for g in goals if g["id"] == cake)["status"] == "new"
        response = await service.client.post(service.url("approve_goal", goal_id=cake), json={})
        assert (response.status_code, response.json()["status"]) == (200, "active")


async def test_behaviours_when_learned_then_lists_action_and_source(service: Any) -> None:
    await step(service, 3)
    behaviours = (await service.client.get(service.url("list_behaviours"))).json()
    assert behaviours[1] == {
        "name": "Bake",
        "preconditions": ["Near Kitchen"],
        "add": ["Bake Cake"],
        "delete": [],
        "action": None,
        "source": "Kitchen",
        "in_network": True,
    }


async def test_network_world_state_when_requested_then_agent_views(service: Any) -> None:
    await step(service, 3)
    network = (await service.client.get(service.url("get_network"))).json()
    assert network["links"][0]["type"] == "goal"
    world = (await service.client.get(service.url("get_world"))).json()
    assert world["robot"]["position"] == [3, 0]
    assert (await service.client.get(service.url("get_state"))).json() == ["Hand Empty"]


async def test_step_when_paused_then_one_tick_and_counter_advances(service: Any) -> None:
    body = await step(service)
    assert body["tick"]["tick"] == 1
    assert body["tick"]["position"] == [1, 0]
    status = (await service.client.get(service.url("get_runner"))).json()
    assert (status["tick"], status["running"]) == (1, False)


async def test_runner_when_paused_then_no_ticks_happen(service: Any) -> None:
    import asyncio

    await asyncio.sleep(0.1)
    assert (await service.client.get(service.url("get_runner"))).json()["tick"] == 0


async def test_runner_when_resumed_then_ticks_then_pause_stops(service: Any) -> None:
    import anyio

    response = await service.client.post(service.url("resume"), json={})
    assert response.json()["running"] is True
    with anyio.fail_after(5):
        while (await service.client.get(service.url("get_runner"))).json()["tick"] < 3:
            await anyio.sleep(0.02)
    paused = (await service.client.post(service.url("pause"), json={})).json()
    assert paused["running"] is False
    await anyio.sleep(0.1)
    assert (await service.client.get(service.url("get_runner"))).json()["tick"] == paused["tick"]


async def test_runner_patch_when_tick_rate_valid_then_changed(service: Any) -> None:
    response = await service.client.patch(service.url("update_runner"), json={"tick_rate": 12.5})
    assert (response.status_code, response.json()["tick_rate"]) == (200, 12.5)


@pytest.mark.parametrize("rate", [0, -1, 1e9, "fast"])
async def test_runner_patch_when_tick_rate_invalid_then_422_naming_field(
    service: Any, rate: Any
) -> None:
    response = await service.client.patch(service.url("update_runner"), json={"tick_rate": rate})
    assert response.status_code == 422
    error = response.json()["errors"][0]
    assert (error["location"], error["field"]) == ("body", "tick_rate")


async def test_reset_when_scenario_unknown_then_422_with_message(service: Any) -> None:
    response = await service.client.post(
        service.url("reset"), json={"scenario": "no-such-scenario", "seed": 1}
    )
    assert response.status_code == 422
    error = response.json()["errors"][0]
    assert (error["location"], error["field"]) == ("body", "scenario")
    assert "no-such-scenario" in error["message"]


async def test_reset_when_scenario_is_a_file_not_offered_then_422(service: Any) -> None:
    response = await service.client.post(
        service.url("reset"), json={"scenario": "/etc/passwd", "seed": 1}
    )
    assert response.status_code == 422


async def test_reset_when_configured_scenario_then_new_run_from_tick_0(service: Any) -> None:
    await step(service, 4)
    before = (await service.client.get(service.url("get_runner"))).json()
    response = await service.client.post(
        service.url("reset"), json={"scenario": before["scenario"], "seed": 7}
    )
    after = response.json()
    assert (after["tick"], after["seed"]) == (0, 7)
    assert after["run_id"] == before["run_id"] + 1
    goals = (await service.client.get(service.url("list_goals"))).json()
    assert [g["name"] for g in goals] == ["Explore"]
    assert (await service.client.get(service.url("get_history"))).json() == []


async def test_runner_status_when_requested_then_lists_scenarios(service: Any) -> None:
    status = (await service.client.get(service.url("get_runner"))).json()
    assert status["scenario"] in status["scenarios"]
    assert set(status) >= {"tick", "running", "scenario", "seed", "tick_rate", "scenarios"}


async def test_history_when_ticks_ran_then_pages_after_n(service: Any) -> None:
    await step(service, 5)
    history = (
        await service.client.get(service.url("get_history"), params={"after": 2, "limit": 2})
    ).json()
    assert [item["tick"] for item in history] == [3, 4]
    assert history[0]["position"] == [3, 0]
    assert history[0]["selected"] == "Bake"
    assert history[0]["goal_changes"] == [{"goal": "Bake Cake", "change": "discovered"}]


@pytest.mark.parametrize("params", [{"limit": 0}, {"after": "x"}])
async def test_history_when_query_invalid_then_422(service: Any, params: dict[str, Any]) -> None:
    response = await service.client.get(service.url("get_history"), params=params)
    assert response.status_code == 422
    assert response.json()["errors"][0]["location"] == "query"


async def test_history_csv_when_ticks_ran_then_one_row_per_tick_with_energy_columns(
    service: Any,
) -> None:
    await step(service, 4)
    response = await service.client.get(service.url("get_history_csv"))
    assert response.headers["content-type"].startswith("text/csv")
    rows = list(csv.reader(io.StringIO(response.text)))
    assert rows[0] == ["tick", "selected", "x", "y", "energy:Bake", "energy:Move to Unexplored"]
    assert rows[1] == ["1", "Move to Unexplored", "1", "0", "", "1.0"]
    assert rows[4] == ["4", "Bake", "4", "0", "5.0", "4.0"]


async def test_tags_when_read_and_rejected_then_both_recorded_with_reason(service: Any) -> None:
    await step(service, 3)
    tags = (await service.client.get(service.url("list_tags"))).json()
    assert [(t["object"], t["accepted"], t["reason"]) for t in tags] == [
        ("Kitchen", True, None),
        ("<script>x</script>", False, "not valid JSON"),
    ]


async def test_healthz_when_running_then_ok_with_last_tick_and_errors(service: Any) -> None:
    health = (await service.client.get(service.url("healthz"))).json()
    assert (health["ok"], health["last_tick_at"], health["error_count"]) == (True, None, 0)
    await step(service)
    health = (await service.client.get(service.url("healthz"))).json()
    assert health["tick"] == 1
    assert health["last_tick_at"] is not None


async def test_tick_when_agent_raises_then_counted_logged_and_loop_survives(
    start_service: Any,
    make_settings: Any,
    scripted_agents: Any,
    caplog: pytest.LogCaptureFixture,
) -> None:
    import anyio

    agents = scripted_agents(fail_at=frozenset({2, 3}))
    async with start_service(make_settings(start_running=True, tick_rate=200), agents) as service:
        with anyio.fail_after(5):
            while (await service.client.get(service.url("healthz"))).json()["tick"] < 5:
                await anyio.sleep(0.02)
        health = (await service.client.get(service.url("healthz"))).json()
    assert (health["ok"], health["error_count"]) == (True, 2)
    assert "scripted failure at tick 3" in health["last_error"]
    assert "tick failed" in caplog.text


async def test_openapi_when_requested_then_documents_every_api_path(service: Any) -> None:
    paths = set((await service.client.get("/openapi.json")).json()["paths"])
    assert paths >= {
        "/api/goals",
        "/api/goals/{goal_id}",
        "/api/goals/{goal_id}/approve",
        "/api/goals/{goal_id}/cancel",
        "/api/goals/{goal_id}/restart",
        "/api/behaviours",
        "/api/network",
        "/api/world",
        "/api/state",
        "/api/history",
        "/api/history.csv",
        "/api/runner",
        "/api/runner/pause",
        "/api/runner/resume",
        "/api/runner/step",
        "/api/runner/reset",
        "/api/events",
        "/healthz",
    }


async def test_api_when_reads_race_a_fast_loop_then_no_errors(
    start_service: Any, make_settings: Any
) -> None:
    import anyio

    async with start_service(make_settings(start_running=True, tick_rate=500)) as service:
        with anyio.fail_after(10):
            for _ in range(30):
                for name in ("list_goals", "get_history", "get_world", "list_behaviours"):
                    assert (await service.client.get(service.url(name))).status_code == 200
        health = (await service.client.get(service.url("healthz"))).json()
    assert health["tick"] > 0
    assert health["error_count"] == 0


async def test_healthz_when_loop_task_died_then_503_not_ok(service: Any) -> None:
    import asyncio

    task = service.app.state.service.runner._task
    task.cancel()
    with pytest.raises(asyncio.CancelledError):
        await task
    response = await service.client.get(service.url("healthz"))
    assert (response.status_code, response.json()["ok"]) == (503, False)
    assert "runner loop ended: cancelled" in response.json()["last_error"]


async def test_history_window_when_ticks_ran_then_last_n_as_columns(service: Any) -> None:
    await step(service, 5)
    window = (
        await service.client.get(service.url("get_history_window"), params={"last": 3})
    ).json()
    items = (
        await service.client.get(service.url("get_history"), params={"after": 2, "limit": 3})
    ).json()
    assert window["ticks"] == [3, 4, 5]
    assert [window["names"][i] for i in window["selected"]] == [i["selected"] for i in items]
    for name, column in window["energies"].items():
        assert column == [i["energies"].get(name) for i in items]
    assert window["goal_changes"] == [{"goal": "Bake Cake", "change": "discovered", "tick": 3}]


async def test_history_window_when_last_zero_then_422(service: Any) -> None:
    response = await service.client.get(service.url("get_history_window"), params={"last": 0})
    assert response.status_code == 422
