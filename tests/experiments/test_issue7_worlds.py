"""Worlds nobody tuned the robot for (issue 7): an ordering trap with one hand, an
impossible goal beside a possible one, three goals of different motivation; the
same-knowledge planner agent. The worlds are test scenarios in `tests/worlds/`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from app.agent.agent import Agent
from app.agent.progress import GoalProgress
from app.experiments.grid_run import TICK_KEYS, motivation_order, run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import load_scenario

WORLDS = Path(__file__).resolve().parents[1] / "worlds"


def world(name: str, *overrides: str) -> Any:
    return load_scenario(str(WORLDS / f"{name}.json"), list(overrides))


def test_impossible_goal_when_beside_possible_one_then_it_fails_the_other_completes_and_it_is_retried_after_backoff() -> (  # noqa: E501
    None
):
    agent = Agent.from_scenario(world("charger-letter"), seed=2)
    events: list[tuple[int, str, str, Any]] = []
    for _ in range(600):
        result = agent.tick()
        for c in result.goal_changes:
            events.append((result.tick, c["goal"], c["change"], c.get("reason") or c.get("retry")))
    charge = [(t, kind, why) for t, g, kind, why in events if g == "Charge Battery"]
    failed = [t for t, kind, _ in charge if kind == "failed"]
    retried = [(t, why) for t, kind, why in charge if kind == "restarted"]
    posted = next(t for t, g, kind, _ in events if g == "Post Letter" and kind == "completed")
    assert failed and failed[0] < posted  # given up, so the letter could be found
    assert "no progress" in next(why for _t, kind, why in charge if kind == "failed")
    window = agent.window
    # retried after the back-off F·2^(k−1) of its k-th failure (F = W here)
    assert retried[0] == (failed[0] + window, f"back-off of {window} ticks over")
    assert retried[1] == (failed[1] + 2 * window, f"back-off of {2 * window} ticks over")
    assert agent.manager.goal("Charge Battery").status.value == "failed"


def test_ordering_trap_when_pure_network_picks_seedling_first_then_run_flagged_stuck() -> None:
    pure = world("garden-trap", "options.avoid_traps=false")
    summary = run_grid(pure, ticks=None, seed=2, record_ticks=False)["summary"]
    assert not summary["objective_completed"]
    stuck = summary["stuck"]
    assert stuck["detected"] and stuck["until_end"]
    assert stuck["length"] >= stuck["window"]
    assert "Plant Seedling" in stuck["goals"]
    assert summary["failed_goals"] == ["Plant Seedling"]


def test_ordering_trap_when_dead_ends_avoided_then_seedling_waits_for_the_soil() -> None:
    result = run_grid(world("garden-trap"), ticks=None, seed=2)
    summary = result["summary"]
    assert summary["objective_completed"]
    assert not summary["stuck"]["detected"]
    ticks = result["ticks"]
    selected = [t["selected"] for t in ticks]
    assert selected.index("Fill Pot") < selected.index("Pick up Seedling")
    vetoes = [a for t in ticks for a in t["avoided"]]
    assert vetoes and {a["behaviour"] for a in vetoes} == {"Pick up Seedling"}
    assert all(a["goals"] == ["Plant Seedling"] for a in vetoes)
    first = next(i for i, t in enumerate(ticks) if t["avoided"])
    assert selected[first] != "Pick up Seedling"


def test_ordering_trap_when_planning_on_then_soil_goes_in_first_and_seedling_is_planted() -> None:
    planned = world("garden-trap", "options.planning=1", "options.avoid_traps=false")
    result = run_grid(planned, ticks=None, seed=2)
    summary = result["summary"]
    assert summary["objective_completed"]
    assert not summary["stuck"]["detected"]
    selected = [t["selected"] for t in result["ticks"]]
    assert selected.index("Fill Pot") < selected.index("Pick up Seedling")


def test_planner_agent_when_dbn_cake_then_bakes_with_the_network_agents_output_shapes() -> None:
    network = run_grid(load_scenario("dbn-cake"), ticks=None, seed=0, stop="objective")
    planner = run_grid(
        load_scenario("dbn-cake"), ticks=None, seed=0, stop="objective", agent_kind="planner"
    )
    assert set(planner["summary"]) == set(network["summary"])
    assert planner["summary"]["agent"] == "planner"
    assert planner["summary"]["objective_completed"]
    assert all(tuple(t) == TICK_KEYS for t in planner["ticks"])
    assert all(t["energies"] == {} for t in planner["ticks"])


@pytest.mark.parametrize("planning", ["0", "1"])
def test_motivation_order_when_three_goals_known_together_then_most_wanted_first(
    planning: str,
) -> None:
    result = sweep(world("three-chores", f"options.planning={planning}"), range(6), progress=None)
    assert result["success_rate"] == 1.0
    judged = [r for r in result["per_seed"] if r["motivation_order"] is not None]
    assert len(judged) >= 4
    assert result["motivation_order"] == 1.0


def test_motivation_order_when_less_wanted_goal_done_first_then_pair_out_of_order() -> None:
    agent = Agent.from_scenario(world("three-chores"), seed=0)
    for name, goal in (("Shelve Book", 1.0), ("Store Toy", 0.6), ("Bin Paper", 0.3)):
        agent.manager.add_goal(name, name, goal, source="box")
        agent.progress.goals[name] = GoalProgress(reachable_tick=5)
    # Store Toy (0.6) at 20 before Shelve Book (1.0) at 30; Bin Paper (0.3) at 40
    order = motivation_order(agent, {"Store Toy": 20, "Shelve Book": 30, "Bin Paper": 40})
    # pairs: (Book, Toy) out of order; (Book, Paper), (Toy, Paper) in order
    assert order == {"in_order": 2, "pairs": 3, "follows": False}
    assert motivation_order(agent, {"Shelve Book": 20, "Store Toy": 30})["follows"] is True


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_ordering_trap_sweep_when_pure_then_every_failed_run_stuck_and_planning_wins_all() -> None:
    pure = sweep(world("garden-trap", "options.avoid_traps=false"), range(30), progress=None)
    planned = sweep(
        world("garden-trap", "options.planning=1", "options.avoid_traps=false"),
        range(30),
        progress=None,
    )
    guarded = sweep(world("garden-trap"), range(30), progress=None)
    failed = round((1 - pure["success_rate"]) * 30)
    assert failed >= 3  # the trap is real
    assert pure["failed_runs"] == {"stuck": failed, "progressing": 0}
    assert planned["success_rate"] == 1.0
    assert guarded["success_rate"] == 1.0


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_planner_agent_when_dbn_cake_sweep_then_network_median_within_one_and_a_half() -> None:
    # 20 seeds keep it bounded on a shared machine; the README's figures are 50 seeds
    network = sweep(load_scenario("dbn-cake"), range(20), progress=None)
    planner = sweep(load_scenario("dbn-cake"), range(20), progress=None, agent_kind="planner")
    assert planner["success_rate"] >= 0.9
    assert network["ticks_median"] <= 1.5 * planner["ticks_median"]


@pytest.mark.slow
def test_doorway_sandwich_when_30_seeds_then_made_every_time_and_never_walled_in() -> None:
    """A world written after the rest (put down next to a doorway walled the robot in
    until put down learned to step aside): the sandwich in every seed, toast never."""
    result = sweep(world("doorway-sandwich"), range(30), optimum=False)
    assert result["success_rate"] == 1.0
    assert result["failed_runs"] == {"stuck": 0, "progressing": 0}
    assert not any("Make Toast" in r["completed_goals"] for r in result["per_seed"])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_unreachable_goal_when_robot_has_nothing_left_to_do_then_it_fails_while_idle_and_letter_is_posted(  # noqa: E501
    seed: int,
) -> None:
    agent = Agent.from_scenario(world("post-stamp-cactus"), seed=seed)
    events: list[tuple[int, str, str, Any]] = []
    for _ in range(400):
        result = agent.tick()
        for c in result.goal_changes:
            events.append((result.tick, c["goal"], c["change"], c.get("reason")))
    posted = next(t for t, g, kind, _ in events if g == "Send Letter" and kind == "completed")
    cactus = [(t, why) for t, g, kind, why in events if g == "Water Cactus" and kind == "failed"]
    assert cactus, "the goal no known behaviour can reach never failed"
    assert all("no chain of known behaviours" in why for _t, why in cactus)
    # once the letter is posted nothing is executable: the robot idles, and the cactus
    # fails while it does (within a window, or a window after its back-off ends)
    after = [(t, why) for t, why in cactus if t > posted]
    assert after and "the robot idle in" in after[0][1]
    assert agent.manager.goal("Send Letter").status.value == "completed"


def test_fence_when_robot_arrives_at_sandpaper_then_picks_it_up_instead_of_walking_back() -> None:
    agent = Agent.from_scenario(world("fence-sand-paint"), seed=0)
    selected: list[str | None] = []
    for _ in range(300):
        result = agent.tick()
        selected.append(result.selected)
        if "Paint the Fence" in agent.manager.goals and (
            agent.manager.goal("Paint the Fence").status.value == "completed"
        ):
            break
    assert agent.manager.goal("Paint the Fence").status.value == "completed"
    walks = [i for i, s in enumerate(selected) if s == "Go to Sandpaper"]
    # the tick after the last step of the walk to the sandpaper picks it up
    assert selected[walks[-1] + 1] == "Pick up Sandpaper"
    assert selected.index("Sand Fence") < selected.index("Pick up Brush")


@pytest.mark.slow
def test_fence_when_20_random_placements_then_painted_in_at_least_19() -> None:
    result = sweep(world("fence-sand-paint"), range(20), optimum=False)
    assert result["success_rate"] >= 0.95


def test_reading_room_when_objects_seen_from_afar_then_robot_walks_up_to_read_their_tags() -> None:
    summary = run_grid(world("reading-room"), ticks=None, seed=0, stop="objective")["summary"]
    assert summary["objective_completed"]
    # the book's room has no door: its tag is never read, so its goal is never learned
    assert "Read Book" not in summary["completed_goals"] + summary["failed_goals"]


def test_handyman_when_map_has_a_sealed_storeroom_then_placed_and_all_three_goals_done() -> None:
    corrupt = 0
    for seed in (0, 1):
        summary = run_grid(world("handyman"), ticks=None, seed=seed, stop="objective")["summary"]
        assert summary["objective_completed"]
        corrupt += summary["faults"]["tag_failure"]
    assert corrupt > 0  # corrupt reads were survived (read again)
