"""More worlds written the way a user writes them (`tests/worlds/`, dbn-cake's
configuration block): a goal already true that the robot must break on the way, a
consumed part two goals want, an assembly whose last goal tempts an early pick-up, a
ladder that must stand before the bulb goes in (one hand), a chain of boxes whose first
offers to lock itself again; and tag reads made corrupt (table 3-1)."""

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


FAULTS = ("faults.action_failure=0.15", "faults.detection_failure=0.1", "faults.tag_failure=0.2")


def test_shelf_when_books_tag_read_corrupt_and_robot_walks_on_then_it_comes_back_to_read_it() -> (
    None
):
    """Seed 5 under faults reads the books' tag corrupt once, walks on and finishes
    exploring: the books' goal (`Shelve Books`) is on that tag only. The failed read makes
    the books unread again (`World.read_again`), so exploring is not over until the robot
    has been back within reading range and learned the goal, and the shelf is filled."""
    run = run_grid(world("shelf-assembly", *FAULTS), ticks=1500, seed=5)
    summary = run["summary"]
    assert any(r["object"] == "books" for r in summary["tags_rejected"])
    learned = [g for t in run["ticks"] for g in t["learned"]["goals"]]
    assert "Shelve Books" in learned
    assert summary["objective_completed"] and summary["all_goals_completed"]


def test_worlds_when_half_the_tag_reads_corrupt_then_every_goal_still_learned() -> None:
    """Half the tag reads corrupt, three seeds, two worlds: every goal a tag holds is
    learned in every run (a corrupt read is read again, on the spot or later)."""
    for name, goals in (
        ("shelf-assembly", {"Build Shelf", "Shelve Books"}),
        ("one-battery", {"Working Torch", "Ticking Clock", "Boil Water"}),
    ):
        for seed in range(3):
            run = run_grid(world(name, "faults.tag_failure=0.5"), ticks=400, seed=seed)
            learned = {g for t in run["ticks"] for g in t["learned"]["goals"]}
            rejected = run["summary"]["tags_rejected"]
            assert goals <= learned, (name, seed, sorted(learned), rejected)


def test_ladder_bulb_when_bulb_picked_up_first_then_put_down_for_the_ladder() -> None:
    """Seed 0 picks up the bulb before the ladder stands: the hand it needs for the ladder
    is full, so the bulb goes down, the ladder up, and the bulb back in."""
    run = run_grid(world("ladder-bulb"), ticks=None, seed=0, stop="objective")
    assert run["summary"]["objective_completed"]
    selected = [t["selected"] for t in run["ticks"]]
    first_bulb, stand = selected.index("Pick up Bulb"), selected.index("Stand Ladder at Lamp")
    assert first_bulb < selected.index("Put down Bulb") < selected.index("Pick up Ladder") < stand
    assert stand < selected.index("Fit Bulb") == len(selected) - 1


def test_key_chain_when_box_offers_to_lock_itself_then_never_locked_and_chain_followed() -> None:
    for seed in range(3):
        run = run_grid(world("key-chain"), ticks=None, seed=seed, stop="objective")
        assert run["summary"]["objective_completed"], seed
        selected = [t["selected"] for t in run["ticks"]]
        assert "Lock Box A" not in selected
        order = [selected.index(b) for b in ("Open Box A", "Take Silver Key", "Open Box B")]
        assert order == sorted(order)
