"""The breakfast world (README "Hierarchical networks"): Make Breakfast taught as a
sub-network of Make Tea and Make Toast, against the same world flattened."""

from __future__ import annotations

from typing import Any

import pytest

from app.experiments.grid_run import run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import load_scenario

LEAVES = {
    "Go to Teabag",
    "Pick up Teabag",
    "Go to Kettle",
    "Brew Tea",
    "Go to Bread",
    "Pick up Bread",
    "Go to Toaster",
    "Toast Bread",
}


def run(name: str, seed: int) -> dict[str, Any]:
    return run_grid(load_scenario(name), ticks=None, seed=seed, stop="objective", optimum=False)


def test_breakfast_when_run_then_tea_and_toast_succeed_and_breakfast_with_the_last() -> None:
    result = run("breakfast", 0)
    assert result["summary"]["objective_completed"]
    ticks = result["ticks"]
    succeeded = [(t["tick"], p) for t in ticks for p in t.get("succeeded", [])]
    assert [p for _tick, p in succeeded] == [
        "Make Breakfast / Make Toast",
        "Make Breakfast / Make Tea",
        "Make Breakfast",
    ]
    # the parent succeeds in the tick its last sub-goal came true, by the tea's Brew Tea
    assert succeeded[1][0] == succeeded[2][0]
    last = next(t for t in ticks if t["tick"] == succeeded[2][0])
    assert last["executed"] == "Brew Tea"
    assert any(
        c["change"] == "completed" and c["goal"] == "Make Breakfast" for c in last["goal_changes"]
    )
    # the top level only ever selects Explore's behaviour or the high-level one; what acts
    # under it is always a low-level behaviour chosen two levels down
    assert {t["selected"] for t in ticks} <= {"Move to Unexplored", "Make Breakfast", None}
    under = [t for t in ticks if t["selected"] == "Make Breakfast" and t.get("executed")]
    assert under and {t["executed"] for t in under} <= LEAVES
    assert all([lvl["behaviour"] for lvl in t["subnetworks"]][0] == "Make Breakfast" for t in under)
    assert all(len(t["subnetworks"]) == 2 for t in under)


def test_breakfast_flat_when_run_then_the_same_behaviours_act_in_one_network() -> None:
    result = run("breakfast-flat", 0)
    assert result["summary"]["objective_completed"]
    selected = {t["selected"] for t in result["ticks"]}
    assert selected - {None, "Move to Unexplored", "Make Breakfast"} <= LEAVES
    assert all("subnetworks" not in t for t in result["ticks"])


@pytest.mark.slow
def test_breakfast_when_50_placements_then_every_run_succeeds_and_no_slower_than_flat() -> None:
    hierarchical = sweep(load_scenario("breakfast"), range(50), optimum=False)
    flat = sweep(load_scenario("breakfast-flat"), range(50), optimum=False)
    assert hierarchical["success_rate"] == 1.0 and flat["success_rate"] >= 0.95
    assert hierarchical["failed_runs"] == {"stuck": 0, "progressing": 0}
    assert hierarchical["oscillations"] == 0
    assert hierarchical["ticks_median"] <= flat["ticks_median"]
    assert hierarchical["ticks_p90"] <= flat["ticks_p90"]
