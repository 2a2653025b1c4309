"""The service driving the real agent (`app.agent`) on the built-in `dbn-cake` scenario."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import anyio
import httpx
import pytest

from app.settings import Settings
from tests.web.real import real_service, settings_maker

pytestmark = pytest.mark.anyio

MAX_TICKS = 600
"""More than the robot needs to find the kitchen in dbn-cake (seed 0: about 130 ticks)."""


@pytest.fixture
def real_settings(database_url: str) -> Callable[..., Settings]:
    return settings_maker(database_url)


async def step_until_discovered(client: httpx.AsyncClient, goal: str) -> dict[str, Any]:
    for _ in range(MAX_TICKS):
        response = await client.post("/api/runner/step", json={})
        assert response.status_code == 200
        goals = {g["name"]: g for g in (await client.get("/api/goals")).json()}
        if goal in goals:
            return goals[goal]
    raise AssertionError(f"{goal} not discovered in {MAX_TICKS} ticks")


async def steps(client: httpx.AsyncClient, count: int) -> None:
    for _ in range(count):
        assert (await client.post("/api/runner/step", json={})).json()["tick"] is not None


async def test_real_agent_when_kitchen_tag_read_then_bake_cake_goal_tag_and_behaviours_stored(
    real_settings: Callable[..., Settings],
) -> None:
    with anyio.fail_after(60):
        async with real_service(real_settings()) as client:
            cake = await step_until_discovered(client, "Bake Cake")
            tags = (await client.get("/api/tags")).json()
            behaviours = (await client.get("/api/behaviours")).json()
            network = (await client.get("/api/network")).json()
            health = (await client.get("/healthz")).json()
    assert (cake["status"], cake["source"], cake["motivation"]) == ("active", "kitchen", 1.0)
    kitchen = next(t for t in tags if t["object"] == "kitchen")
    assert kitchen["accepted"] is True
    assert kitchen["raw"]["id"] == "kitchen"
    assert any(g["name"] == "Bake Cake" for g in kitchen["raw"]["goals"])
    from_kitchen = {b["name"] for b in behaviours if b["source"] == "kitchen"}
    assert "Bake" in from_kitchen
    assert {n["id"] for n in network["nodes"]} >= {"Bake Cake", "Bake"}
    assert health["error_count"] == 0


async def test_real_agent_when_restarted_then_run_continues_exactly_as_without_restart(
    real_settings: Callable[..., Settings], tmp_path: Any, migrated_template: Any
) -> None:
    import shutil

    other = tmp_path / "uninterrupted.db"
    shutil.copyfile(migrated_template, other)

    def strip(history: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
        return [(h["tick"], h["selected"], h["position"], h["energies"]) for h in history]

    async def lower(client: httpx.AsyncClient, goal: dict[str, Any]) -> None:
        response = await client.patch(f"/api/goals/{goal['id']}", json={"motivation": 0.2})
        assert response.status_code == 200

    with anyio.fail_after(120):
        async with real_service(real_settings()) as client:
            cake = await step_until_discovered(client, "Bake Cake")
            await lower(client, cake)
            await steps(client, 5)
            stopped_at = (await client.get("/api/runner")).json()["tick"]
        async with real_service(real_settings()) as client:
            goals = {g["name"]: g for g in (await client.get("/api/goals")).json()}
            assert goals["Bake Cake"]["motivation"] == 0.2
            assert (await client.get("/api/runner")).json()["tick"] == stopped_at
            await steps(client, 10)
            interrupted = (await client.get("/api/history", params={"limit": 5000})).json()

        async with real_service(real_settings(database_url=f"sqlite:///{other}")) as client:
            cake = await step_until_discovered(client, "Bake Cake")
            await lower(client, cake)
            await steps(client, 15)
            uninterrupted = (await client.get("/api/history", params={"limit": 5000})).json()
    assert interrupted[-1]["tick"] == stopped_at + 10
    assert strip(interrupted) == strip(uninterrupted)


async def test_real_agent_when_served_live_then_discovery_streams_as_goal_event(
    start_live_server: Any, real_settings: Callable[..., Settings], sse_reader: Any
) -> None:
    from app.web.runner import DefaultAgentFactory

    settings = real_settings(start_running=True, tick_rate=400)
    with anyio.fail_after(60):
        async with start_live_server(settings, DefaultAgentFactory()) as live:
            async with httpx.AsyncClient() as client, client.stream("GET", live.url("events")) as r:
                events = sse_reader(r)
                assert (await events.next()).event == "snapshot"
                frame = await events.until(
                    lambda f: f.event == "goal" and f.data["goal"]["name"] == "Bake Cake"
                )
                await client.post(live.url("pause"), json={})
    assert frame.data["change"] == "discovered"
    assert frame.data["goal"]["source"] == "kitchen"


async def test_real_agent_when_vault_door_read_then_or_entry_stored_and_served(
    real_settings: Callable[..., Settings],
) -> None:
    # vault-key-or-card, seed 1: the door's tag (read near tick 60) teaches Unlock Vault,
    # whose OR entry reaches the store and GET /api/behaviours as {"any": [...]}
    async with real_service(real_settings(scenario="vault-key-or-card", seed=1)) as client:
        await step_until_discovered(client, "Open Vault")
        response = await client.get("/api/behaviours")
        assert response.status_code == 200
        unlock = next(b for b in response.json() if b["name"] == "Unlock Vault")
        assert {"any": ["Have Key", "Have Key Card"]} in unlock["preconditions"]
        await steps(client, 3)
        again = await client.get("/api/behaviours")
        assert again.status_code == 200
