"""After a failed tick every tick the run made still has its decision record: the first
tick made after a failure keeps the agent's snapshot from before it, which replays of the
ticks after the failure start from (a replay cannot go through the failure). The records
equal those a service storing every record (``history.store_records``) gives; the failed
tick answers 404 saying that it failed and why."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx
import pytest

from app.scenarios.schema import ScenarioSpec
from app.store import repository
from app.web.deps import ServiceState
from app.web.runner import AgentLike, DefaultAgentFactory
from tests.web.real import steps
from tests.web.test_replayed_records import service_and_client, settings_for

pytestmark = pytest.mark.anyio

FAILING = frozenset({23, 24, 47})
"""Ticks whose action raises (two in a row, then one more), in the run and in replays."""


class FailingAgents(DefaultAgentFactory):
    """The real agent, whose tick raises in the middle (after it read the tags and
    decided, before it acted) at the ticks of `FAILING`: a behaviour's fault."""

    def create(self, spec: ScenarioSpec, *, seed: int, require_approval: bool | None) -> AgentLike:
        return failing(super().create(spec, seed=seed, require_approval=require_approval))

    def restore(self, spec: ScenarioSpec, snapshot: dict[str, Any]) -> AgentLike:
        return failing(super().restore(spec, snapshot))


def failing(agent: AgentLike) -> AgentLike:
    act = agent._act  # type: ignore[attr-defined]

    def act_or_fail(*args: Any) -> Any:
        now = agent.tick_count  # type: ignore[attr-defined]
        if now in FAILING:
            raise RuntimeError(f"injected fault at tick {now}")
        return act(*args)

    agent._act = act_or_fail  # type: ignore[attr-defined]
    return agent


async def play(client: httpx.AsyncClient) -> None:
    """70 steps (70 ticks, 3 of them failed), a motivation change right after the first
    failed tick."""
    await steps(client, 23)  # the 23rd step is the failed tick 23
    goal = (await client.get("/api/goals")).json()[0]["id"]
    assert (await client.patch(f"/api/goals/{goal}", json={"motivation": 0.4})).status_code == 200
    await steps(client, 47)


async def stored_ticks(service: ServiceState) -> list[int]:
    with service.sessions() as session:
        rows = repository.ticks_after(session, run_id=service.runner.run_id, after=0, limit=999)
        return [row.tick for row in rows]


async def test_records_after_failed_ticks_when_replayed_then_equal_the_stored_ones(
    tmp_path: Path, migrated_template: Path
) -> None:
    answers: dict[int, Any] = {}
    stored_settings = settings_for(tmp_path, migrated_template, "stored", "dbn-cake", True)
    async with service_and_client(stored_settings, FailingAgents()) as (service, client):
        await play(client)
        made = await stored_ticks(service)
        assert made == [t for t in range(1, 70 + 1) if t not in FAILING]
        for tick in made:
            response = await client.get(f"/api/ticks/{tick}")
            assert response.status_code == 200, response.text
            answers[tick] = response.json()
    replayed_settings = settings_for(tmp_path, migrated_template, "replayed", "dbn-cake", False)
    async with service_and_client(replayed_settings, FailingAgents()) as (service, client):
        await play(client)
        assert await stored_ticks(service) == made
        health = (await client.get("/healthz")).json()
        assert health["error_count"] == len(FAILING)
        for tick in [made[-1], made[0], *reversed(made[1:-1])]:
            response = await client.get(f"/api/ticks/{tick}")
            assert response.status_code == 200, f"tick {tick}: {response.text}"
            assert response.json() == answers[tick], f"tick {tick}"
        service.runner.records = type(service.runner.records)()  # nothing kept
        for tick in (25, 26, 48):  # the first ticks after a failure, asked first
            response = await client.get(f"/api/ticks/{tick}")
            assert response.status_code == 200, f"tick {tick}: {response.text}"
            assert response.json() == answers[tick], f"tick {tick}"
        for tick in sorted(FAILING):
            failed = await client.get(f"/api/ticks/{tick}")
            assert failed.status_code == 404
            detail = failed.json()["detail"]
            assert detail == (
                f"tick {tick} of run {service.runner.run_id} failed (RuntimeError: injected "
                f"fault at tick {tick}): it has no decision record"
            )
            steps_of = await client.get(f"/api/ticks/{tick}/iterations")
            assert (steps_of.status_code, steps_of.json()["detail"]) == (404, detail)
        after = (await client.get("/api/ticks/25/iterations")).json()
        assert (after["matches_stored"], after["replay"]["snapshot_tick"]) == (True, 24)
