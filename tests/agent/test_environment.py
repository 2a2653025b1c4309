"""The environment manager: sensed vs internal propositions (§3.3, DESIGN.md)."""

from __future__ import annotations

from dataclasses import replace

from app.agent.environment import EnvironmentManager
from app.engine.model import WorldState
from app.sim.grid import parse_map
from app.sim.world import Action, ActionType, GridWorld, ObjectSpec, WorldConfig

MAP = """
2 2 2 2 2 2
2 9 0 0 0 2
2 0 0 0 0 2
2 2 2 2 2 2
"""


def sugar_world() -> GridWorld:
    parsed = parse_map(MAP)
    assert parsed.robot is not None
    objects = (ObjectSpec("sugar", "Sugar", cell=(2, 1)), ObjectSpec("eggs", "Eggs", cell=(4, 2)))
    w = GridWorld(WorldConfig(parsed.grid, parsed.robot, objects))
    w.reset(0)
    return w


def test_world_state_when_object_adjacent_then_found_near_hand_and_exploration_sensed() -> None:
    w = sugar_world()
    env = EnvironmentManager(["Sugar", "Eggs"], ["Oven Off"])
    state = env.world_state(w.state())
    assert set(state.names()) == {
        "Sugar Found",
        "Near Sugar",
        "Hand Empty",
        "Unexplored",
        "Oven Off",
    }


def test_world_state_when_object_held_then_have_and_hand_full_and_not_found() -> None:
    w = sugar_world()
    w.step(Action(ActionType.PICK_UP, "Sugar"))
    names = set(EnvironmentManager(["Sugar", "Eggs"]).world_state(w.state()).names())
    assert {"Have Sugar", "Hand Full"} <= names
    assert not {"Sugar Found", "Near Sugar", "Hand Empty"} & names


def test_apply_when_lists_name_sensed_propositions_then_only_internal_ones_change() -> None:
    env = EnvironmentManager(["Sugar"], ["Need Sugar", "Mixed", "Near Sugar"])
    assert list(env.internal.values()) == ["Need Sugar", "Mixed"]  # sensed one ignored
    made_true, made_false = env.apply(["Unmixed", "Sugar", "Hand Empty"], ["Mixed", "Need Sugar"])
    assert made_true == ["Unmixed", "Sugar"]
    assert made_false == ["Need Sugar", "Mixed"]
    assert env.is_sensed("hand  empty") and not env.is_sensed("Sugar")


def test_restore_when_goal_restarted_then_owned_propositions_back_to_initial_values() -> None:
    env = EnvironmentManager([], ["Oven Off", "Other"])
    env.apply(["Oven On", "Cake"], ["Oven Off"])
    env.restore(["Oven On", "Oven Off", "Cake"], ["Oven Off"])
    assert set(env.internal.values()) == {"Oven Off", "Other"}


def test_graded_state_when_object_remembered_then_near_degree_one_minus_walk_over_d() -> None:
    # Eggs at (4, 2), remembered, not next to the robot: the walks to its free neighbours
    # (3, 2) and (4, 1) are 3 and 4, so w = 3; D = 6: d(Near Eggs) = 1 − 3/6 = 0.5 (G-1).
    # Sugar is next to the robot: Near Sugar is true and gets no degree.
    w = sugar_world()
    sim = replace(w.state(), known=(("sugar", (2, 1)), ("eggs", (4, 2))))
    env = EnvironmentManager(["Sugar", "Eggs"])
    world = env.world_state(sim)
    graded = env.graded_state(world, sim, {(3, 2): 3, (4, 1): 4}, longest=6)
    assert graded.degrees == {"near eggs": 0.5}
    assert graded.degree("Near Sugar") == 1.0 and graded.keys == world.keys
    assert env.graded_state(world, sim, {(3, 2): 7}, longest=6) == world  # 1 − 7/6 < 0
    assert env.graded_state(world, sim, {}, longest=6) == WorldState(world.values())
