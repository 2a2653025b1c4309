"""Dead-end avoidance in worlds with ordering traps (`app.agent.traps`; the worlds are test
scenarios in `tests/worlds/`, each a different kind of trap)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from app.experiments.grid_run import run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import load_scenario

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
TRAPS = ["tea-milk-last", "tea-everything-on-the-cup", "gate-sheep", "soup-salt", "errands"]


def world(name: str, *overrides: str) -> Any:
    return load_scenario(str(WORLDS / f"{name}.json"), list(overrides))


def first(ticks: list[dict[str, Any]], proposition: str) -> int:
    return next(i for i, t in enumerate(ticks) if proposition in t["state"])


def test_tea_when_guard_off_then_milk_first_and_stuck_and_on_then_milk_last() -> None:
    off = run_grid(world("tea-milk-last", "options.avoid_traps=false"), ticks=None, seed=2)
    assert not off["summary"]["objective_completed"]
    assert off["summary"]["stuck"]["detected"] and off["summary"]["stuck"]["until_end"]
    assert "Have Milk" in off["ticks"][-1]["state"]

    on = run_grid(world("tea-milk-last"), ticks=None, seed=2)
    assert on["summary"]["objective_completed"]
    ticks = on["ticks"]
    selected = [t["selected"] for t in ticks]
    assert selected.index("Pick up Milk") > first(ticks, "Water in Cup")
    vetoes = [a for t in ticks for a in t["avoided"]]
    assert {a["behaviour"] for a in vetoes} == {"Pick up Milk"}
    assert all(a["goals"] == ["Make Tea"] and "unreachable" in a["reason"] for a in vetoes)


def test_gate_when_guard_on_then_closed_only_after_the_sheep_is_in() -> None:
    for seed in (0, 1):
        result = run_grid(world("gate-sheep"), ticks=None, seed=seed)
        assert result["summary"]["objective_completed"]
        ticks = result["ticks"]
        selected = [t["selected"] for t in ticks]
        assert selected.index("Close Gate") >= first(ticks, "Sheep in Pen")  # decision state
    off = run_grid(world("gate-sheep", "options.avoid_traps=false"), ticks=None, seed=0)
    assert not off["summary"]["objective_completed"]
    assert off["summary"]["failed_goals"] == ["Pen Sheep"]


def test_guard_when_no_trap_then_dbn_cake_tick_for_tick_unchanged() -> None:
    on = run_grid(load_scenario("dbn-cake"), ticks=200, seed=1, optimum=False)
    off = run_grid(
        load_scenario("dbn-cake", ["options.avoid_traps=false"]), ticks=200, seed=1, optimum=False
    )
    assert [t["selected"] for t in on["ticks"]] == [t["selected"] for t in off["ticks"]]
    assert not any(t["avoided"] for t in on["ticks"])


@pytest.mark.slow
@pytest.mark.timeout(1800)
@pytest.mark.parametrize("name", TRAPS)
def test_trap_world_sweep_when_guard_on_then_at_least_95_percent_and_off_then_trapped(
    name: str,
) -> None:
    guarded = sweep(world(name), range(20), progress=None, optimum=False)
    assert guarded["success_rate"] >= 0.95
    failed = round((1 - guarded["success_rate"]) * 20)
    assert guarded["failed_runs"]["stuck"] + guarded["failed_runs"]["progressing"] == failed
    pure = sweep(world(name, "options.avoid_traps=false"), range(20), progress=None, optimum=False)
    assert pure["success_rate"] < guarded["success_rate"]  # the trap is real
    assert pure["failed_runs"]["progressing"] == 0  # and every trapped run is flagged stuck


def test_jammed_lock_when_key_fails_three_times_then_suspended_and_crowbar_used() -> None:
    result = run_grid(world("chest-jammed"), ticks=None, seed=1)
    summary = result["summary"]
    assert summary["objective_completed"] and summary["failed_goals"] == []
    assert summary["faults"]["action_failure"] == 3  # three tries, then it is left out
    selected = [t["selected"] for t in result["ticks"]]
    assert selected.count("Unlock with Key") == 3
    assert "Force with Crowbar" in selected
    held = [a for t in result["ticks"] for a in t["avoided"]]
    assert held and all(a["behaviour"] == "Unlock with Key" for a in held)
    assert "failed 3 times in a row" in held[0]["reason"]


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_jammed_lock_sweep_when_suspension_then_at_least_95_percent() -> None:
    result = sweep(world("chest-jammed"), range(20), progress=None, optimum=False)
    assert result["success_rate"] >= 0.95


def test_errands_when_the_parcel_cannot_be_stamped_then_it_is_left_and_coffee_made() -> None:
    result = run_grid(world("errands"), ticks=None, seed=2)
    summary = result["summary"]
    assert summary["objective_completed"]
    assert "Send Parcel" not in summary["completed_goals"]
    vetoes = {a["behaviour"] for t in result["ticks"] for a in t["avoided"] if a["goals"]}
    assert "Pick up Parcel" in vetoes
    ticks = result["ticks"]
    coffee = next(i for i, t in enumerate(ticks) if t["selected"] == "Brew")
    assert not any("Have Parcel" in t["state"] for t in ticks[:coffee])  # the hand kept free
