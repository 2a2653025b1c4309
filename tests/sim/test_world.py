"""The simulator: moves, sensing, memory, planning, hand, placement, determinism."""

from __future__ import annotations

from dataclasses import replace

import pytest

from app.sim.grid import Cell, chebyshev, manhattan, parse_map
from app.sim.world import Action, ActionType, GridWorld, ObjectSpec, WorldConfig

CORRIDOR = """
2 2 2 2 2 2 2 2
2 9 0 0 0 0 0 2
2 2 2 2 2 2 0 2
2 0 0 0 0 0 0 2
2 2 2 2 2 2 2 2
"""

ROOMY = "\n".join(["2" * 12] + ["2" + "0" * 10 + "2"] * 8 + ["2" * 12]).replace("0", "9", 1)


def world(text: str = CORRIDOR, objects: tuple[ObjectSpec, ...] = (), **kw: int) -> GridWorld:
    parsed = parse_map(text)
    assert parsed.robot is not None
    return GridWorld(WorldConfig(parsed.grid, parsed.robot, objects, **kw))


def explore(w: GridWorld, limit: int = 200) -> int:
    steps = 0
    while w.state().unexplored and steps < limit:
        assert w.step(Action(ActionType.EXPLORE)).ok
        steps += 1
    return steps


def test_reset_when_started_then_only_cells_around_robot_are_remembered() -> None:
    w = world()
    w.reset(0)
    rows = w.memory.rows({})
    known = {(x, y) for y, row in enumerate(rows) for x, c in enumerate(row) if c != "0"}
    assert known == set(w.grid.around((1, 1), 1))
    assert rows[1][:3] == "211"


def test_explore_when_stepping_then_one_cell_to_a_four_neighbour_each_tick() -> None:
    w = world()
    w.reset(0)
    before = w.state().robot
    for _ in range(10):
        result = w.step(Action(ActionType.EXPLORE))
        assert manhattan(before, result.state.robot) == 1
        before = result.state.robot


def test_explore_when_map_fully_sensed_then_explored_and_explore_fails() -> None:
    w = world()
    w.reset(0)
    steps = explore(w)
    assert not w.state().unexplored
    assert w.memory.unknown == 0 or all(not w.memory.is_frontier(c) for c in w.grid.floor())
    assert 0 < steps < 30
    result = w.step(Action(ActionType.EXPLORE))
    assert not result.ok and "no reachable unexplored" in result.message


def test_path_to_frontier_when_memory_changes_then_the_kept_answer_is_not_reused() -> None:
    w = world()
    w.reset(0)
    path = w.memory.path_to_frontier(w.robot)
    assert path == [(2, 1)]
    w.memory.objects["x"] = (2, 1)  # an object now blocks the only way on
    assert w.memory.path_to_frontier(w.robot) is None
    del w.memory.objects["x"]
    assert w.memory.path_to_frontier(w.robot) == path
    w.memory.sense(w.grid, (2, 1), {})  # the cells around (2, 1) are known now
    assert w.memory.path_to_frontier(w.robot) == [(2, 1), (3, 1)]


def test_go_to_when_route_runs_through_unknown_cells_then_no_path_is_assumed() -> None:
    obj = ObjectSpec("x", "X", cell=(1, 3))
    w = world(objects=(obj,))
    w.reset(0)
    w.memory.objects["x"] = (1, 3)  # told where it is, but the way there is unknown
    result = w.step(Action(ActionType.GO_TO, "X"))
    assert not result.ok and "no known path" in result.message
    assert result.state.robot == (1, 1)


def test_go_to_when_route_known_then_follows_shortest_path_to_a_cell_next_to_object() -> None:
    obj = ObjectSpec("x", "X", cell=(1, 3))
    w = world(objects=(obj,))
    w.reset(0)
    explore(w)
    ticks = 0
    while "x" not in w.state().near:
        result = w.step(Action(ActionType.GO_TO, "X"))
        assert result.ok
        ticks += 1
        assert ticks < 30
    assert manhattan(w.state().robot, (1, 3)) == 1
    assert w.step(Action(ActionType.GO_TO, "X")).message == "already there"


def test_pick_up_when_hand_full_then_second_object_refused() -> None:
    objects = (ObjectSpec("a", "A", cell=(2, 1)), ObjectSpec("b", "B", cell=(1, 2)))
    w = world(ROOMY, objects)
    w.reset(0)
    assert w.step(Action(ActionType.PICK_UP, "A")).ok
    assert w.state().hand == "a"
    assert w.state().object("a").cell is None
    refused = w.step(Action(ActionType.PICK_UP, "B"))
    assert not refused.ok and "hand is full" in refused.message


def test_pick_up_when_not_portable_or_not_adjacent_then_refused() -> None:
    objects = (ObjectSpec("oven", "Oven", cell=(2, 1), portable=False),)
    w = world(objects=objects)
    w.reset(0)
    result = w.step(Action(ActionType.PICK_UP, "Oven"))
    assert not result.ok and "cannot be carried" in result.message
    far = world(objects=(ObjectSpec("x", "X", cell=(5, 1)),))
    far.reset(0)
    assert "not next to it" in far.step(Action(ActionType.PICK_UP, "X")).message


def test_use_when_object_held_then_used_up_and_hand_empty() -> None:
    w = world(objects=(ObjectSpec("a", "A", cell=(2, 1)),))
    w.reset(0)
    assert w.step(Action(ActionType.PICK_UP, "A")).ok
    result = w.step(Action(ActionType.USE, "A"))
    assert result.ok and result.used == "a"
    assert result.state.hand is None
    assert result.state.object("a").used
    assert not w.step(Action(ActionType.USE, "A")).ok


def test_action_from_data_when_unknown_type_or_missing_target_then_error() -> None:
    with pytest.raises(ValueError, match="unknown action type 'fly'"):
        Action.from_data({"type": "fly"})
    with pytest.raises(ValueError, match="needs a target"):
        Action.from_data({"type": "go_to"})
    assert Action.from_data(None).type is ActionType.WAIT


def roomy(region: tuple[int, int, int, int] | None = None) -> GridWorld:
    objects = tuple(ObjectSpec(f"o{i}", f"O{i}", random=True, region=region) for i in range(4))
    return world(ROOMY, objects)


def cells_of(w: GridWorld) -> dict[str, Cell]:
    return {o.id: o.cell for o in w.state().objects if o.cell is not None}


def test_reset_when_same_seed_then_same_placement_and_other_seeds_differ() -> None:
    a, b = roomy(), roomy()
    a.reset(7)
    b.reset(7)
    assert cells_of(a) == cells_of(b)
    placements = set()
    for seed in range(10):
        a.reset(seed)
        placements.add(tuple(sorted(cells_of(a).items())))
    assert len(placements) > 5


def test_reset_when_random_placement_then_spacing_region_and_robot_distance_kept() -> None:
    w = roomy(region=(5, 1, 10, 8))
    for seed in range(20):
        w.reset(seed)
        cells = list(cells_of(w).values())
        assert all(5 <= x <= 10 for x, _ in cells)
        assert all(chebyshev(c, w.config.robot) >= 2 for c in cells)
        assert all(chebyshev(p, q) >= 2 for i, p in enumerate(cells) for q in cells[i + 1 :])


def test_step_when_same_seed_and_actions_then_identical_states_tick_by_tick() -> None:
    a, b = roomy(), roomy()
    assert a.reset(3) == b.reset(3)
    for _ in range(40):
        assert a.step(Action(ActionType.EXPLORE)) == b.step(Action(ActionType.EXPLORE))


def test_to_data_when_loaded_into_fresh_world_then_continues_identically() -> None:
    a = roomy()
    a.reset(5)
    for _ in range(10):
        a.step(Action(ActionType.EXPLORE))
    b = roomy()
    b.reset(0)
    b.load_data(a.to_data())
    assert b.state() == a.state()
    for _ in range(20):
        assert a.step(Action(ActionType.EXPLORE)) == b.step(Action(ActionType.EXPLORE))


def test_respawn_when_object_used_then_back_at_its_start_cell() -> None:
    w = world(objects=(ObjectSpec("a", "A", cell=(2, 1)),))
    w.reset(0)
    w.step(Action(ActionType.PICK_UP, "A"))
    w.step(Action(ActionType.USE, "A"))
    assert w.respawn(["a"]) == ["a"]
    assert w.state().object("a") == replace(w.state().object("a"), cell=(2, 1), used=False)


SEALED = """
2 2 2 2 2 2 2 2 2 2
2 9 0 0 0 0 2 0 0 2
2 0 0 0 0 0 2 0 0 2
2 0 0 0 0 0 2 2 2 2
2 2 2 2 2 2 2 2 2 2
"""


def test_reset_when_map_has_a_sealed_room_then_random_objects_placed_where_the_robot_reaches() -> (
    None
):
    # the room at x 7-8, y 1-2 is floor no door leads to: a fixed object may stand there
    # (seen through the wall, never reached), random ones go where the robot can walk
    objects = (
        ObjectSpec("coin", "Coin", cell=(7, 1)),
        *(ObjectSpec(f"o{i}", f"O{i}", random=True) for i in range(3)),
    )
    w = world(SEALED, objects)
    sealed = {(7, 1), (8, 1), (7, 2), (8, 2)}
    for seed in range(15):
        w.reset(seed)
        cells = cells_of(w)
        assert cells["coin"] == (7, 1)
        assert not {cells[f"o{i}"] for i in range(3)} & sealed


def test_reset_when_no_room_for_the_objects_then_error_says_how_much_reachable_floor() -> None:
    objects = tuple(ObjectSpec(f"o{i}", f"O{i}", random=True) for i in range(9))
    w = world(SEALED, objects)
    with pytest.raises(ValueError, match=r"reach \(14 cells\) for 9 objects at spacing 2"):
        w.reset(0)


HALL = """
2 2 2 2 2 2 2 2 2 2
2 9 0 0 0 0 0 0 0 2
2 0 0 0 0 0 0 0 0 2
2 2 2 2 2 2 2 2 2 2
"""


def test_explore_when_object_seen_beyond_tag_range_then_unexplored_until_its_tag_was_in_range() -> (
    None
):
    # sense radius 5 shows the lamp at (7, 2) after a few steps; tags read at 1
    w = world(HALL, (ObjectSpec("lamp", "Lamp", cell=(7, 2)),), sense_radius=5, tag_radius=1)
    w.reset(0)
    reads: list[int] = []
    steps = 0
    while w.state().unexplored and steps < 40:
        assert w.step(Action(ActionType.EXPLORE)).ok
        steps += 1
        if "lamp" in w.state().in_tag_range:
            reads.append(steps)
    assert reads, "exploring ended before the lamp's tag was ever in reading range"
    assert chebyshev(w.state().robot, (7, 2)) <= 1
    assert not w.state().unexplored and w.memory.unread == set()


def test_explore_when_unread_object_unreachable_then_exploring_still_ends() -> None:
    w = world(SEALED, (ObjectSpec("coin", "Coin", cell=(7, 1)),), sense_radius=5, tag_radius=1)
    w.reset(0)
    assert explore(w) < 40
    assert not w.state().unexplored and "coin" in w.memory.objects
    assert "coin" in w.memory.unread  # seen through the wall, its tag never in range


def test_memory_when_snapshotted_then_unread_objects_kept() -> None:
    w = world(SEALED, (ObjectSpec("coin", "Coin", cell=(7, 1)),), sense_radius=5, tag_radius=1)
    w.reset(0)
    explore(w)
    again = world(SEALED, (ObjectSpec("coin", "Coin", cell=(7, 1)),), sense_radius=5, tag_radius=1)
    again.load_data(w.to_data())
    assert again.memory.unread == {"coin"}


@pytest.mark.parametrize("tag_radius", [1, 5])
def test_explore_when_tag_read_again_after_map_explored_then_goes_back_within_reading_range(
    tag_radius: int,
) -> None:
    """A tag that could not be read (`read_again`) is unexplored again even when every
    cell is known, also when tags are read as far as the robot senses."""
    w = world(
        ROOMY, (ObjectSpec("lamp", "Lamp", cell=(10, 8)),), sense_radius=2, tag_radius=tag_radius
    )
    w.reset(0)
    explore(w)
    assert not w.state().unexplored and w.memory.unknown == 0
    w.step(Action(ActionType.GO_TO, "Lamp"))
    far = w.state()
    while chebyshev(far.robot, (10, 8)) <= tag_radius:  # walk away from it first
        w.robot = (1, 1)
        far = w.state()
    w.read_again("lamp")
    assert w.state().unexplored and w.memory.unread == {"lamp"}
    steps = explore(w)
    assert 0 < steps < 40
    assert chebyshev(w.state().robot, (10, 8)) <= tag_radius
    assert "lamp" in w.state().in_tag_range
    assert not w.state().unexplored and w.memory.unread == set()


def test_read_again_when_object_never_seen_then_nothing_changes() -> None:
    w = world(ROOMY, (ObjectSpec("lamp", "Lamp", cell=(10, 8)),), sense_radius=2)
    w.reset(0)
    w.read_again("lamp")
    w.read_again("no such object")
    assert w.memory.unread == set()
