"""Three more worlds written the way a user writes them (`tests/worlds/`, dbn-cake's
configuration block): a goal already true that the robot must break on the way, a
consumed part two goals want, and an assembly whose last goal tempts an early pick-up."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from app.experiments.grid_run import run_grid
from app.scenarios.loader import load_scenario

WORLDS = Path(__file__).resolve().parents[1] / "worlds"


def world(name: str, *overrides: str) -> Any:
    return load_scenario(str(WORLDS / f"{name}.json"), list(overrides))


def test_parcel_door_when_posted_then_door_opened_on_the_way() -> None:
    """Goals are achievement goals (completed once, as the GUI's completed goals):
    `Keep Door Closed`, true when its tag is read, is completed then and not kept
    afterwards, so nothing closes the door again."""
    run = run_grid(world("parcel-door"), ticks=None, seed=0, stop="objective")
    summary = run["summary"]
    assert summary["objective_completed"]
    assert {"Keep Door Closed", "Post the Parcel"} <= set(summary["completed_goals"])
    selected = [t["selected"] for t in run["ticks"]]
    assert selected.index("Open Door") < selected.index("Post Parcel") == len(selected) - 1
    assert "Close Door" not in selected


def test_one_battery_when_torch_fitted_then_clock_fails_and_kettle_still_boiled() -> None:
    summary = run_grid(world("one-battery"), ticks=400, seed=0)["summary"]
    assert {"Boil Water", "Working Torch"} <= set(summary["completed_goals"])
    assert "Ticking Clock" in summary["failed_goals"]


def test_shelf_when_books_picked_up_early_then_the_retry_plans_them_down() -> None:
    """Seed 4 picks up the books before the low board is found; the pure network never
    puts them down, so both goals fail (`retry_planning=0`). Retried with the look-ahead
    (`retry_planning`, default 1) the robot puts them down, builds and fills the shelf."""
    pure = run_grid(world("shelf-assembly", "options.retry_planning=0"), ticks=400, seed=4)
    assert not pure["summary"]["objective_completed"]
    assert {"Build Shelf", "Shelve Books"} <= set(pure["summary"]["failed_goals"])
    run = run_grid(world("shelf-assembly"), ticks=None, seed=4, stop="objective")
    assert run["summary"]["objective_completed"]
    selected = [t["selected"] for t in run["ticks"]]
    failed_at = next(
        i for i, t in enumerate(run["ticks"]) if "Build Shelf" in str(t["goal_changes"])
    )
    assert "Put down Books" in selected[failed_at:]
    assert selected.index("Screw Shelf") < selected.index("Fill Shelf")
