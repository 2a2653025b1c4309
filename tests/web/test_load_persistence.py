"""Persistence without a snapshot per tick: the agent's snapshot every `snapshot_every`
ticks, goal commands journalled before they are acknowledged, and a restart that replays
the ticks and commands after the snapshot to exactly the state of a run never stopped."""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import select, update

from app.agent.agent import Agent
from app.scenarios.loader import load_scenario
from app.store.db import make_engine, make_sessionmaker
from app.store.models import CommandRow, Run, TickRow
from app.web.runner import DefaultAgentFactory

pytestmark = pytest.mark.anyio


def crash_image(url: str, dest: Path) -> str:
    """The database as a kill -9 now would leave it (committed transactions only)."""
    source = sqlite3.connect(url.removeprefix("sqlite:///"))
    target = sqlite3.connect(dest)
    try:
        source.backup(target)
    finally:
        source.close()
        target.close()
    return f"sqlite:///{dest}"


def stored(url: str) -> tuple[int, int | None, list[tuple[int, str, str, float | None]], list[int]]:
    """The newest run's snapshot tick, its snapshot's own tick, journal and history ticks."""
    engine = make_engine(url)
    try:
        with make_sessionmaker(engine)() as session:
            run = session.scalars(select(Run).order_by(Run.id.desc())).first()
            assert run is not None
            journal = [
                (c.tick, c.command, c.goal, c.motivation)
                for c in session.scalars(select(CommandRow).order_by(CommandRow.id))
            ]
            ticks = list(session.scalars(select(TickRow.tick).order_by(TickRow.tick)))
            return run.tick, (run.snapshot or {}).get("tick"), journal, ticks
    finally:
        engine.dispose()


async def step(service: Any, times: int = 1) -> None:
    for _ in range(times):
        assert (await service.client.post(service.url("step"), json={})).status_code == 200


async def goal_id(service: Any, name: str) -> int:
    goals = (await service.client.get(service.url("list_goals"))).json()
    return int(next(g["id"] for g in goals if g["name"] == name))


async def patch(service: Any, name: str, motivation: float) -> None:
    url = service.url("update_goal", goal_id=await goal_id(service, name))
    response = await service.client.patch(url, json={"motivation": motivation})
    assert response.status_code == 200


def runner_of(service: Any) -> Any:
    return service.app.state.service.runner


async def test_snapshot_when_every_3_ticks_then_taken_at_multiples_and_commands_journalled(
    start_service: Any, make_settings: Any, database_url: str
) -> None:
    async with start_service(make_settings(snapshot_every=3)) as service:
        await step(service, 4)
        await patch(service, "Explore", 0.4)
        # acknowledged: the command is in the journal, after the snapshot of tick 3
        assert stored(database_url) == (3, 3, [(4, "motivation", "Explore", 0.4)], [1, 2, 3, 4])
        await step(service)
        assert stored(database_url)[:3] == (3, 3, [(4, "motivation", "Explore", 0.4)])
        await step(service)
        # tick 6 took a snapshot: it includes the command, the journal is empty
        assert stored(database_url) == (6, 6, [], [1, 2, 3, 4, 5, 6])
        await step(service)
    # a stop writes the snapshot of the last tick
    assert stored(database_url) == (7, 7, [], [1, 2, 3, 4, 5, 6, 7])


async def test_restart_when_killed_between_snapshots_then_state_equals_uninterrupted_run(
    start_service: Any, make_settings: Any, tmp_path: Path
) -> None:
    settings = make_settings(scenario="dbn-cake", snapshot_every=7)
    async with start_service(settings, DefaultAgentFactory()) as first:
        await step(first, 10)
        await patch(first, "Explore", 0.6)
        await step(first, 6)
        await patch(first, "Explore", 0.8)
        await patch(first, "Explore", 0.7)
        await step(first, 3)
        image = crash_image(settings.database_url, tmp_path / "crash.db")
        expected = runner_of(first).agent.snapshot()
        snapshot_tick, _, journal, ticks = stored(image)
        assert (snapshot_tick, len(journal), ticks[-1]) == (14, 2, 19)
        async with start_service(
            make_settings(scenario="dbn-cake", snapshot_every=7, database_url=image),
            DefaultAgentFactory(),
        ) as second:
            runner = runner_of(second)
            assert runner.agent.snapshot() == expected
            assert (runner.tick, runner.error_count) == (19, 0)
            await step(first, 5)
            await step(second, 5)
            assert runner.agent.snapshot() == runner_of(first).agent.snapshot()

    reference = Agent.from_scenario(load_scenario("dbn-cake"), seed=0)
    for _ in range(10):
        reference.tick()
    reference.set_motivation("Explore", 0.6)
    for _ in range(6):
        reference.tick()
    reference.set_motivation("Explore", 0.8)
    reference.set_motivation("Explore", 0.7)
    for _ in range(3):
        reference.tick()
    assert reference.snapshot() == expected


async def test_restart_when_replayed_tick_differs_from_stored_then_error_reported(
    start_service: Any, make_settings: Any, tmp_path: Path
) -> None:
    settings = make_settings(snapshot_every=100)
    async with start_service(settings) as service:
        await step(service, 5)
        image = crash_image(settings.database_url, tmp_path / "crash.db")
    engine = make_engine(image)
    try:
        with make_sessionmaker(engine).begin() as session:
            session.execute(update(TickRow).where(TickRow.tick == 3).values(selected="Other"))
    finally:
        engine.dispose()
    async with start_service(make_settings(snapshot_every=100, database_url=image)) as service:
        health = (await service.client.get(service.url("healthz"))).json()
    assert health["tick"] == 5
    assert health["error_count"] == 1
    assert "diverged at tick 3" in health["last_error"]


async def test_restart_when_killed_after_a_learning_tick_then_goal_ids_and_rows_kept(
    start_service: Any, make_settings: Any, tmp_path: Path
) -> None:
    settings = make_settings(snapshot_every=50)
    async with start_service(settings) as service:
        await step(service, 4)  # tick 3 taught Bake Cake
        goals = (await service.client.get(service.url("list_goals"))).json()
        await patch(service, "Bake Cake", 0.25)
        image = crash_image(settings.database_url, tmp_path / "crash.db")
    async with start_service(make_settings(snapshot_every=50, database_url=image)) as service:
        after = (await service.client.get(service.url("list_goals"))).json()
        behaviours = (await service.client.get(service.url("list_behaviours"))).json()
        status = (await service.client.get(service.url("get_runner"))).json()
    cake = next(g for g in goals if g["name"] == "Bake Cake")
    changed = {**cake, "motivation": 0.25, "version": cake["version"] + 1}
    assert after == [g if g["name"] != "Bake Cake" else changed for g in goals]
    assert [b["name"] for b in behaviours] == ["Move to Unexplored", "Bake"]
    assert status["tick"] == 4
