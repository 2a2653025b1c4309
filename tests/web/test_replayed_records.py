"""Decision records recomputed by replay (`app.web.past.replayed_record`) are the records
the service stored before (``history.store_records``): two services play the same run,
one storing every tick's record and one storing none, with the same goal and control
commands after the same ticks, and ``GET /api/ticks/{tick}`` answers the same on both,
for every tick, asked in any order."""

from __future__ import annotations

import shutil
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest
from sqlalchemy import update

from app.settings import Settings
from app.store import repository
from app.store.models import TickRow
from app.web.app import create_app
from app.web.deps import ServiceState
from app.web.past import replayed_record
from app.web.runner import AgentFactory
from tests.web.real import steps

pytestmark = pytest.mark.anyio


@asynccontextmanager
async def service_and_client(
    settings: Settings, agents: AgentFactory | None = None
) -> AsyncIterator[tuple[ServiceState, httpx.AsyncClient]]:
    app = create_app(settings, agents=agents)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1") as client:
            yield app.state.service, client


def settings_for(folder: Path, template: Path, name: str, scenario: str, store: bool) -> Settings:
    path = folder / f"{name}.db"
    shutil.copyfile(template, path)
    return Settings(
        database_url=f"sqlite:///{path}",
        scenario=scenario,
        seed=0,
        start_running=False,
        snapshot_every=20,
        history={"store_records": store},
    )


async def play(client: httpx.AsyncClient) -> int:
    """140 ticks with motivation changes, a ban and a force between them; returns the
    last tick."""
    await steps(client, 17)
    goals = (await client.get("/api/goals")).json()
    goal = goals[0]["id"]
    assert (await client.patch(f"/api/goals/{goal}", json={"motivation": 0.35})).status_code == 200
    await steps(client, 11)
    behaviours = [b["name"] for b in (await client.get("/api/behaviours")).json()]
    banned = await client.post(f"/api/behaviours/{behaviours[0]}/forbid", json={"ticks": 4})
    assert banned.status_code == 200, banned.text
    await steps(client, 13)
    forced = await client.post(f"/api/behaviours/{behaviours[-1]}/force", json={"ticks": 2})
    assert forced.status_code == 200, forced.text
    await steps(client, 21)
    assert (await client.patch(f"/api/goals/{goal}", json={"motivation": 0.9})).status_code == 200
    await steps(client, 78)
    return int((await client.get("/api/runner")).json()["tick"])


@pytest.mark.parametrize("scenario", ["dbn-cake", "warehouse-slippery"])
async def test_replayed_records_when_asked_in_any_order_then_equal_the_stored_ones(
    tmp_path: Path, migrated_template: Path, scenario: str
) -> None:
    stored_settings = settings_for(tmp_path, migrated_template, "stored", scenario, True)
    replayed_settings = settings_for(tmp_path, migrated_template, "replayed", scenario, False)
    answers: dict[int, Any] = {}
    async with service_and_client(stored_settings) as (service, client):
        last = await play(client)
        for tick in range(1, last + 1):
            response = await client.get(f"/api/ticks/{tick}")
            assert response.status_code == 200, response.text
            answers[tick] = response.json()
        with service.sessions() as session:
            rows = repository.ticks_after(session, run_id=service.runner.run_id, after=0, limit=999)
            assert all(row.record is not None for row in rows)
            logged = repository.command_log(session, run_id=service.runner.run_id, after_id=0)
            assert len(logged) == 4
    assert any(answers[t]["world"]["objects"] for t in answers)
    assert len(answers[last]["goals"]) > len(answers[1]["goals"]), "it learns a goal from a tag"
    async with service_and_client(replayed_settings) as (service, client):
        assert await play(client) == last
        with service.sessions() as session:
            rows = repository.ticks_after(session, run_id=service.runner.run_id, after=0, limit=999)
            assert len(rows) == last and all(row.record is None for row in rows)
        order = [last, 1, *range(last - 1, 1, -1)]  # newest, oldest, then backwards
        for tick in order:
            response = await client.get(f"/api/ticks/{tick}")
            assert response.status_code == 200, response.text
            assert response.json() == answers[tick], f"tick {tick}"
        # each replay fills its snapshot's span: a handful of replays for every tick
        assert service.runner.records.replays <= 2 * (last // 20 + 2)
        again = replayed_record(service, service.runner.run_id, 7)
        assert again is replayed_record(service, service.runner.run_id, 7)  # kept
        missing = await client.get(f"/api/ticks/{last + 1}")
        assert missing.status_code == 404


async def test_replayed_record_when_stored_tick_differs_then_409_and_earlier_ticks_served(
    tmp_path: Path, migrated_template: Path
) -> None:
    settings = settings_for(tmp_path, migrated_template, "changed", "dbn-cake", False)
    async with service_and_client(settings) as (service, client):
        await steps(client, 30)
        with service.sessions.begin() as session:
            session.execute(
                update(TickRow)
                .where(TickRow.run_id == service.runner.run_id, TickRow.tick == 25)
                .values(selected="Not A Behaviour")
            )
        changed = await client.get("/api/ticks/25")
        assert changed.status_code == 409
        assert "does not make its stored tick 25" in changed.json()["detail"]
        before = await client.get("/api/ticks/24")  # same span, made before tick 25
        assert before.status_code == 200 and before.json()["tick"] == 24
        assert (await client.get("/api/ticks/10")).status_code == 200
