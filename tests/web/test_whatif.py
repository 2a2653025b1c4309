"""What-if, the motivation a behaviour needs, fork and the compare window, against the
real agent (`dbn-cake`, seed 0) and a real SQLite file."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from app.settings import Settings
from tests.web.real import real_service, settings_maker, steps

pytestmark = pytest.mark.anyio

TICK = 135
"""A tick after the kitchen's tag is read (about tick 130): the robot goes to the eggs."""


@pytest.fixture
def real_settings(database_url: str) -> Callable[..., Settings]:
    return settings_maker(database_url, snapshot_every=25)


def decision_of(body: dict[str, Any]) -> dict[str, Any]:
    keys = ("selected", "runner_up", "margin", "reason", "threshold", "iterations")
    return {k: body[k] for k in (*keys, "behaviours", "network", "world", "goals")}


async def test_whatif_when_no_change_then_the_stored_tick_is_decided_again_exactly(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 140)
        stored = (await client.get(f"/api/ticks/{TICK}")).json()
        again = (await client.post("/api/whatif", json={"tick": TICK})).json()
        assert decision_of(again) == decision_of(stored)
        assert again["tick"] == TICK
        current = (await client.post("/api/whatif", json={})).json()
        assert current["tick"] == 141  # the current agent's next tick


async def test_whatif_when_motivation_changed_then_decision_differs_and_run_untouched(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 140)
        stored = (await client.get(f"/api/ticks/{TICK}")).json()
        goals = (await client.get("/api/goals")).json()
        status = (await client.get("/api/runner")).json()
        assert stored["selected"] == "Go to Eggs"
        response = await client.post(
            "/api/whatif", json={"tick": TICK, "motivations": {"Bake Cake": 0.0}}
        )
        assert response.status_code == 200
        changed = response.json()
        assert changed["selected"] == "Move to Unexplored"
        bake = next(g for g in changed["goals"] if g["name"] == "Bake Cake")
        assert bake["motivation"] == 0.0
        for behaviour in changed["behaviours"]:
            assert abs(sum(behaviour["parts"].values()) - behaviour["energy"]) <= 1e-9
        assert (await client.get(f"/api/ticks/{TICK}")).json() == stored
        assert (await client.get("/api/goals")).json() == goals
        assert (await client.get("/api/runner")).json() == status
        await steps(client, 1)  # the run goes on as if nothing was asked
        assert (await client.get("/api/ticks/141")).json()["tick"] == 141


async def test_whatif_when_params_changed_then_threshold_follows(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 20)
        body = (await client.post("/api/whatif", json={"tick": 10, "params": {"theta": 3}})).json()
        assert body["threshold"] == pytest.approx(3 * 0.9 ** (body["iterations"] - 1))
        assert body["change"]["params"] == {"theta": 3}


async def test_whatif_when_bad_input_then_422_that_says_what(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 5)
        cases = [
            ({"motivations": {"Explor": 0.5}}, "unknown goal 'Explor' (did you mean 'Explore'?)"),
            ({"params": {"thta": 3}}, "unknown parameter 'thta' (did you mean 'theta'?)"),
            ({"options": {"comitment": 1}}, "unknown option 'comitment' (did you mean"),
            ({"params": {"threshold_decay": 2}}, "params.threshold_decay"),
        ]
        for body, message in cases:
            response = await client.post("/api/whatif", json=body)
            assert response.status_code == 422, body
            assert message in response.json()["detail"], response.json()
        assert (
            await client.post("/api/whatif", json={"motivations": {"Explore": 2}})
        ).status_code == 422
        assert (await client.post("/api/whatif", json={"tik": 3})).status_code == 422
        response = await client.post("/api/whatif", json={"tick": 50})
        assert response.status_code == 404
        assert "tick 50 is not stored in run 1" in response.json()["detail"]


async def test_whatif_motivation_when_searched_then_smallest_winning_value_or_never(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 140)
        body = {"tick": TICK, "goal": "Bake Cake", "behaviour": "Go to Eggs"}
        answer = (await client.post("/api/whatif/motivation", json=body)).json()
        assert "bisection" in answer["method"]
        value, below = answer["motivation"], answer["loses_at"]
        assert 0 < value <= 1 and below is not None and value - below <= 1e-3
        wins = await client.post(
            "/api/whatif", json={"tick": TICK, "motivations": {"Bake Cake": value}}
        )
        loses = await client.post(
            "/api/whatif", json={"tick": TICK, "motivations": {"Bake Cake": below}}
        )
        assert wins.json()["selected"] == "Go to Eggs"
        assert loses.json()["selected"] != "Go to Eggs"

        never = {"tick": TICK, "goal": "Explore", "behaviour": "Bake"}  # Bake is not executable
        answer = (await client.post("/api/whatif/motivation", json=never)).json()
        assert (answer["answer"], answer["motivation"]) == ("never", None)
        assert len(answer["scan"]) == 21

        unknown = {"tick": TICK, "goal": "Explore", "behaviour": "Bak"}
        response = await client.post("/api/whatif/motivation", json=unknown)
        assert response.status_code == 422 and "did you mean 'Bake'" in response.json()["detail"]


async def test_fork_when_past_tick_changed_then_new_current_run_with_origin_and_compare(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 120)
        original = (await client.get("/api/ticks/101")).json()
        response = await client.post("/api/runs/fork", json={"tick": 101, "params": {"theta": 12}})
        assert response.status_code == 200
        forked = response.json()
        assert (forked["run_id"], forked["origin_run_id"], forked["origin_tick"]) == (2, 1, 101)
        assert forked["tick"] == 100
        await steps(client, 10)
        first = (await client.get("/api/ticks/101")).json()
        assert first["threshold"] == pytest.approx(12 * 0.9 ** (first["iterations"] - 1))
        assert (await client.get("/api/ticks/101?run=1")).json() == original
        assert (await client.get("/api/ticks/100")).status_code == 404  # not a tick of run 2
        runs = {r["id"]: r for r in (await client.get("/api/runs")).json()}
        assert runs[2]["origin_run_id"] == 1 and runs[2]["overrides"]["params"] == {"theta": 12}
        window = (await client.get("/api/history/window?last=500")).json()
        assert window["ticks"] == list(range(101, 111))
        window = (await client.get("/api/history/window?last=500&run=1")).json()
        assert window["ticks"] == list(range(1, 121))
        assert (await client.get("/api/history/window?run=9")).status_code == 404
    async with real_service(real_settings()) as client:  # restarted: the fork continues
        assert (await client.get("/api/runner")).json()["run_id"] == 2
        await steps(client, 1)
        later = (await client.get("/api/ticks/111")).json()
        assert later["threshold"] == pytest.approx(12 * 0.9 ** (later["iterations"] - 1))


async def test_fork_when_no_change_then_the_fork_repeats_the_original(
    real_settings: Callable[..., Settings],
) -> None:
    async with real_service(real_settings()) as client:
        await steps(client, 60)
        original = [(await client.get(f"/api/ticks/{t}")).json() for t in range(31, 41)]
        assert (await client.post("/api/runs/fork", json={"tick": 31})).status_code == 200
        await steps(client, 10)
        forked = [(await client.get(f"/api/ticks/{t}")).json() for t in range(31, 41)]
        assert [decision_of(f) for f in forked] == [decision_of(o) for o in original]
