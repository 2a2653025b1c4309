"""Breakpoints, force and forbid over HTTP and SSE, against the real agent (`dbn-cake`)
and a real SQLite file (`app.web.control`, `app.web.routes.control`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import anyio
import httpx
import pytest

from app.settings import Settings
from tests.web.real import real_service, settings_maker
from tests.web.test_load_persistence import crash_image

pytestmark = pytest.mark.anyio

EXPLORE = "Move to Unexplored"


@pytest.fixture
def real_settings(database_url: str) -> Callable[..., Settings]:
    return settings_maker(database_url, tick_rate=200.0)


async def step(client: httpx.AsyncClient) -> dict[str, Any]:
    response = await client.post("/api/runner/step", json={})
    assert response.status_code == 200
    tick: dict[str, Any] = response.json()["tick"]
    return tick


@pytest.mark.parametrize(
    ("body", "where", "message"),
    [
        ({"kind": "nope"}, ["body"], "does not match any of the expected tags"),
        ({}, ["body"], "Unable to extract tag using discriminator 'kind'"),
        (
            {"kind": "energy_crosses", "behaviour": "Bake"},
            ["body", "energy_crosses", "value"],
            "Field required",
        ),
        (
            {"kind": "energy_crosses", "behaviour": "Bake", "value": 1, "direction": "sideways"},
            ["body", "energy_crosses", "direction"],
            "Input should be 'up', 'down' or 'either'",
        ),
        ({"kind": "stuck", "window": 1}, ["body", "stuck", "window"], "greater than or equal to 2"),
        (
            {"kind": "selection_changed", "value": 3},
            ["body", "selection_changed", "value"],
            "Extra inputs",
        ),
        (
            {"kind": "behaviour_selected", "behaviour": "x" * 201},
            ["body", "behaviour_selected", "behaviour"],
            "at most 200",
        ),
    ],
)
async def test_post_breakpoint_when_invalid_then_422_naming_the_field(
    real_settings: Callable[..., Settings], body: dict[str, Any], where: list[str], message: str
) -> None:
    async with real_service(real_settings()) as client:
        response = await client.post("/api/breakpoints", json=body)
        listed = (await client.get("/api/breakpoints")).json()
    assert response.status_code == 422
    error = response.json()["errors"][0]
    assert [error["location"], *(error["field"].split(".") if error["field"] else [])] == where
    assert message in error["message"]
    assert listed == []


async def test_breakpoints_when_added_listed_and_removed_then_ids_and_404(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        first = await client.post(
            "/api/breakpoints",
            json={"kind": "energy_crosses", "behaviour": "Bake", "value": 20, "direction": "up"},
        )
        second = await client.post(
            "/api/breakpoints", json={"kind": "behaviour_selected", "behaviour": "Go to Eggs"}
        )
        listed = (await client.get("/api/breakpoints")).json()
        removed = await client.request("DELETE", "/api/breakpoints/1", json={})
        again = await client.request("DELETE", "/api/breakpoints/1", json={})
        control = (await client.get("/api/control")).json()
    assert (first.status_code, second.status_code) == (201, 201)
    assert first.json() == {
        "id": 1,
        "kind": "energy_crosses",
        "behaviour": "Bake",
        "value": 20.0,
        "direction": "up",
        "hits": 0,
    }
    assert [b["id"] for b in listed] == [1, 2]
    assert removed.status_code == 200 and removed.json()["id"] == 1
    assert again.status_code == 404 and again.json()["detail"] == "no breakpoint 1"
    assert control == {
        "forced": [],
        "forbidden": [],
        "breakpoints": [
            {"id": 2, "kind": "behaviour_selected", "behaviour": "Go to Eggs", "hits": 0}
        ],
        "last_hit": None,
    }


async def test_forbid_and_force_over_http_change_the_selection_and_the_tick_record(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        assert (await step(client))["selected"] == EXPLORE
        bad = await client.post(f"/api/behaviours/{EXPLORE}/forbid", json={"ticks": 0})
        not_int = await client.post(f"/api/behaviours/{EXPLORE}/forbid", json={"ticks": "3"})
        forbid = await client.post(f"/api/behaviours/{EXPLORE}/forbid", json={"ticks": 2})
        banned = [await step(client), await step(client)]
        after = await step(client)
        force = await client.post(f"/api/behaviours/{EXPLORE}/force", json={"ticks": 5})
        release = await client.post(f"/api/behaviours/{EXPLORE}/release", json={})
        release_again = await client.post(f"/api/behaviours/{EXPLORE}/release", json={})
    assert (bad.status_code, not_int.status_code) == (422, 422)
    assert (bad.json()["errors"][0]["location"], bad.json()["errors"][0]["field"]) == (
        "body",
        "ticks",
    )
    assert forbid.status_code == 200
    assert forbid.json()["forbidden"] == [{"behaviour": EXPLORE, "ticks": 2}]
    # the only behaviour the robot knows at the start is forbidden: it waits
    assert [t["selected"] for t in banned] == [None, None]
    assert [t["control"]["forbidden"] for t in banned] == [[EXPLORE], [EXPLORE]]
    assert [t["control"]["left"]["forbidden"] for t in banned] == [
        [{"behaviour": EXPLORE, "ticks": 1}],
        [],
    ]
    assert after["selected"] == EXPLORE and after["control"]["forbidden"] == []
    assert force.json()["forced"] == [{"behaviour": EXPLORE, "ticks": 5}]
    assert release.status_code == 200 and release.json()["forced"] == []
    assert release_again.status_code == 404
    assert "neither forced nor forbidden" in release_again.json()["detail"]


async def test_breakpoints_and_forces_survive_a_restart_before_and_after_a_snapshot(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings(snapshot_every=1000)) as client:
        await client.post("/api/breakpoints", json={"kind": "goal_discovered", "goal": "Bake Cake"})
        await client.post(f"/api/behaviours/{EXPLORE}/force", json={"ticks": 10})
        for _ in range(3):
            await step(client)
    # restarted: snapshot of tick 3 was written at shutdown; the journal replays nothing
    async with real_service(real_settings(snapshot_every=1000)) as client:
        first = (await client.get("/api/control")).json()
        await client.post("/api/breakpoints", json={"kind": "stuck", "window": 50})
        await step(client)
        health = (await client.get("/healthz")).json()
    async with real_service(real_settings(snapshot_every=1000)) as client:
        second = (await client.get("/api/control")).json()
        runner = (await client.get("/api/runner")).json()
    assert first["forced"] == [{"behaviour": EXPLORE, "ticks": 7}]
    assert [b["kind"] for b in first["breakpoints"]] == ["goal_discovered"]
    assert second["forced"] == [{"behaviour": EXPLORE, "ticks": 6}]
    assert [(b["id"], b["kind"]) for b in second["breakpoints"]] == [
        (1, "goal_discovered"),
        (2, "stuck"),
    ]
    assert runner["tick"] == 4
    assert health["error_count"] == 0


async def test_breakpoint_when_goal_discovered_then_running_service_pauses_at_that_tick(
    real_settings: Callable[..., Settings],
) -> None:
    with anyio.fail_after(60):
        async with real_service(real_settings(tick_rate=500.0)) as client:
            await client.post(
                "/api/breakpoints", json={"kind": "goal_discovered", "goal": "Bake Cake"}
            )
            await client.post("/api/runner/resume", json={})
            while (await client.get("/api/runner")).json()["running"]:
                await anyio.sleep(0.05)
            await anyio.sleep(0.2)  # no tick may follow the paused one
            runner = (await client.get("/api/runner")).json()
            control = (await client.get("/api/control")).json()
            goals = {g["name"]: g for g in (await client.get("/api/goals")).json()}
    hit = control["last_hit"]
    assert hit["reason"] == "goal Bake Cake discovered"
    assert (hit["id"], hit["kind"], hit["running"]) == (1, "goal_discovered", False)
    assert runner["tick"] == hit["tick"]
    assert "Bake Cake" in goals
    assert control["breakpoints"][0]["hits"] == 1


async def test_sse_breakpoint_event_arrives_after_its_tick_and_the_runner_is_paused(
    start_live_server: Any, real_settings: Callable[..., Settings], sse_reader: Any
) -> None:
    settings = real_settings(tick_rate=500.0)
    with anyio.fail_after(60):
        async with (
            start_live_server(settings, real=True) as live,
            httpx.AsyncClient(base_url=live.base_url) as client,
            client.stream("GET", "/api/events") as response,
        ):
            events = sse_reader(response)
            assert (await events.next()).event == "snapshot"
            added = await client.post("/api/breakpoints", json={"kind": "selection_changed"})
            assert added.status_code == 201
            await client.post("/api/runner/resume", json={})
            seen: list[Any] = []
            while not seen or seen[-1].event != "breakpoint":
                seen.append(await events.next())
            hit = seen[-1]
            after = await events.next()
            while after.event != "runner":
                after = await events.next()
            runner = (await client.get("/api/runner")).json()
    ticks = [f for f in seen if f.event == "tick"]
    assert ticks[-1].data["tick"] == hit.data["tick"]  # the tick event came first
    assert hit.data["kind"] == "selection_changed" and hit.data["running"] is False
    assert hit.data["reason"].startswith(f"selection changed: {EXPLORE} → ")
    assert hit.data["reason"] == f"selection changed: {EXPLORE} → {ticks[-1].data['selected']}"
    assert after.data["running"] is False
    assert runner["running"] is False and runner["tick"] == hit.data["tick"]


async def test_a_crash_image_between_snapshots_replays_the_journalled_control_commands(
    real_settings: Callable[..., Settings], tmp_path: Path
) -> None:
    settings = real_settings(snapshot_every=1000)
    async with real_service(settings) as client:
        await step(client)
        await client.post("/api/breakpoints", json={"kind": "selection_changed"})
        await client.post("/api/breakpoints", json={"kind": "stuck"})
        await client.request("DELETE", "/api/breakpoints/2", json={})
        await client.post(f"/api/behaviours/{EXPLORE}/forbid", json={"ticks": 4})
        banned = [(await step(client))["selected"] for _ in range(2)]
        await client.post(f"/api/behaviours/{EXPLORE}/force", json={"ticks": 9})
        await step(client)
        image = crash_image(settings.database_url, tmp_path / "crash.db")
    async with real_service(real_settings(database_url=image)) as client:
        control = (await client.get("/api/control")).json()
        runner = (await client.get("/api/runner")).json()
        health = (await client.get("/healthz")).json()
    assert banned == [None, None]
    assert runner["tick"] == 4
    assert control["forced"] == [{"behaviour": EXPLORE, "ticks": 8}]
    assert control["forbidden"] == []  # the force lifted the ban
    assert [(b["id"], b["kind"]) for b in control["breakpoints"]] == [(1, "selection_changed")]
    assert health["error_count"] == 0  # every replayed tick matched its row
