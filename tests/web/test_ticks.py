"""`GET /api/ticks/{tick}` and its iterations against the real agent and a real SQLite file."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from app.settings import Settings
from tests.web.real import real_service, settings_maker, steps

pytestmark = pytest.mark.anyio

KEYS = {
    "tick",
    "selected",
    "runner_up",
    "margin",
    "reason",
    "threshold",
    "iterations",
    "behaviours",
    "network",
    "world",
    "goals",
}
PARTS = {
    "goal",
    "protected_goal",
    "environment",
    "predecessor",
    "successor",
    "conflictor",
    "carried_over",
    "normalisation",
}


@pytest.fixture
def real_settings(database_url: str) -> Callable[..., Settings]:
    return settings_maker(database_url, snapshot_every=20)


async def test_ticks_when_stored_then_record_adds_up_and_agrees_with_history(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 150)
        history = {h["tick"]: h for h in (await client.get("/api/history?limit=500")).json()}
        for tick in (1, 60, 131, 150):
            record = (await client.get(f"/api/ticks/{tick}")).json()
            assert KEYS <= set(record), record.keys()
            assert record["tick"] == tick
            assert record["selected"] == history[tick]["selected"]
            assert record["reason"] in {
                "most_energy",
                "commitment",
                "tie_break",
                "only_executable",
                "none",
            }
            energies = history[tick]["energies"]
            assert {b["name"]: b["energy"] for b in record["behaviours"]} == energies
            for behaviour in record["behaviours"]:
                assert set(behaviour["parts"]) == PARTS
                assert abs(sum(behaviour["parts"].values()) - behaviour["energy"]) <= 1e-9
            # the network drawn is the decision's own: its behaviour nodes carry the same
            # energies as the record, and every link joins drawn nodes
            nodes = {n["id"]: n for n in record["network"]["nodes"]}
            for behaviour in record["behaviours"]:
                assert nodes[behaviour["name"]]["energy"] == behaviour["energy"]
            for link in record["network"]["links"]:
                assert link["source"] in nodes and link["target"] in nodes
            assert record["world"]["robot"] == history[tick]["position"]
            assert {"memory", "objects", "path", "held"} <= set(record["world"])
            assert all({"name", "motivation", "status"} <= set(g) for g in record["goals"])
            if record["runner_up"] is not None:
                by_name = {b["name"]: b for b in record["behaviours"]}
                win, second = by_name[record["selected"]], by_name[record["runner_up"]]
                assert record["margin"] == pytest.approx(
                    win["energy"] + win["bonus"] - second["energy"] - second["bonus"]
                )
        before = (await client.get("/api/ticks/131")).json()
        await steps(client, 30)
        assert (await client.get("/api/ticks/131")).json() == before
    async with real_service(real_settings()) as client:  # after a restart
        assert (await client.get("/api/ticks/131")).json() == before


async def test_ticks_when_iterations_asked_then_recomputed_and_matching_the_stored_tick(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 45)
        stored = (await client.get("/api/ticks/43")).json()
        response = await client.get("/api/ticks/43/iterations")
        assert response.status_code == 200
        body = response.json()
        assert body["source"] == "recomputed"
        assert body["replay"]["snapshot_tick"] == 40  # snapshot_every 20: ticks 41, 42 replayed
        assert body["replay"]["ticks"] == 2
        assert body["matches_stored"] is True
        assert body["selected"] == stored["selected"]
        assert len(body["steps"]) == stored["iterations"]
        last = body["steps"][-1]
        assert last["selected"] == stored["selected"]
        assert last["energies"] == {b["name"]: b["energy"] for b in stored["behaviours"]}


async def test_ticks_when_not_stored_then_404_with_what_is_stored(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 3)
        response = await client.get("/api/ticks/99")
        assert response.status_code == 404
        assert response.json()["detail"] == "tick 99 is not stored in run 1 (stored: 1 to 3)"
        response = await client.get("/api/ticks/2?run=77")
        assert (response.status_code, response.json()["detail"]) == (404, "no run 77")
        assert (await client.get("/api/ticks/-1")).status_code == 422
        assert (await client.get("/api/ticks/2?run=1")).status_code == 200


async def test_get_tick_when_a_sub_network_decided_then_both_levels_are_recorded(
    real_settings: Callable[..., Settings],
) -> None:
    """In `breakfast` the high-level behaviours run their sub-networks: a stored tick in
    which one did holds the top level's record and every sub-network's decision under it,
    and the low-level behaviour that acted is one the sub-network selected."""
    async with real_service(real_settings(scenario="breakfast")) as client:
        nested: dict[str, Any] | None = None
        plain: dict[str, Any] | None = None
        for _ in range(120):
            await steps(client, 1)
            tick = (await client.get("/api/runner")).json()["tick"]
            record = (await client.get(f"/api/ticks/{tick}")).json()
            if record["subnetworks"]:
                nested = nested or record
            else:
                plain = plain or record
            if nested and plain:
                break
        assert nested is not None and plain is not None
        level = nested["subnetworks"][0]
        assert level["path"][0] == nested["selected"]
        assert nested["executed"] == nested["subnetworks"][-1]["selected"]
        assert nested["executed"] in nested["subnetworks"][-1]["executable"]
        assert set(level["energies"]) >= set(level["executable"])
        assert (plain["subnetworks"], plain["executed"]) == ([], None)


async def test_get_tick_when_the_guard_kept_a_dead_end_out_then_the_record_says_why(
    real_settings: Callable[..., Settings],
) -> None:
    """In the one-hand tea world the guard keeps Pick up Milk out of the network before the
    water is in (seed 2, from tick 116); the stored record of such a tick names it with the
    goal it would strand, and a tick before has none."""
    world = str(Path(__file__).resolve().parents[1] / "worlds" / "tea-milk-last.json")
    async with real_service(real_settings(scenario=world, seed=2)) as client:
        await steps(client, 117)
        before = (await client.get("/api/ticks/100")).json()
        assert before["avoided"] == []
        record = (await client.get("/api/ticks/117")).json()
        assert [a["behaviour"] for a in record["avoided"]] == ["Pick up Milk"]
        assert record["avoided"][0]["goals"] == ["Make Tea"]
        assert "unreachable" in record["avoided"][0]["reason"]
        names = {b["name"] for b in record["behaviours"]}
        assert "Pick up Milk" not in names and "Go to Milk" in names
