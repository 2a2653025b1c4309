"""Put down (issue 7 item 1): the held object goes onto a free neighbouring cell and stays."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from app.engine.model import Behaviour
from app.sim.grid import GridMap, neighbours4, parse_map
from app.sim.planner import optimal_plan
from app.sim.world import (
    Action,
    ActionType,
    GridWorld,
    ObjectSpec,
    WorldConfig,
    put_down_cell,
)

# Robot at (1, 1), milk at (2, 1) next to it, the tea bag at (5, 1); row 2 is a second lane.
TWO_LANES = """
2 2 2 2 2 2 2
2 9 4 0 0 5 2
2 0 0 0 0 0 2
2 2 2 2 2 2 2
"""


def config(text: str = TWO_LANES) -> WorldConfig:
    parsed = parse_map(text)
    assert parsed.robot is not None
    objects = tuple(
        ObjectSpec(oid, name, cell=parsed.markers[marker][0], marker=marker)
        for oid, name, marker in (("milk", "Milk", "4"), ("bag", "Tea Bag", "5"))
        if marker in parsed.markers
    )
    return WorldConfig(parsed.grid, parsed.robot, objects)


def holding_milk() -> GridWorld:
    w = GridWorld(config())
    w.reset(0)
    assert w.step(Action(ActionType.PICK_UP, "Milk")).ok
    return w


def test_action_from_data_when_put_down_then_target_optional() -> None:
    assert Action.from_data({"type": "put_down"}) == Action(ActionType.PUT_DOWN)
    assert Action.from_data({"type": "put_down", "target": "Milk"}).target == "Milk"


def test_put_down_when_holding_then_first_free_neighbour_and_remembered() -> None:
    w = holding_milk()
    result = w.step(Action(ActionType.PUT_DOWN))
    assert result.ok, result.message
    # N of (1, 1) is a wall; E (2, 1) is free again and blocks nothing (row 2 goes round).
    assert result.state.hand is None
    assert result.state.object("milk").cell == (2, 1)
    assert dict(result.state.known)["milk"] == (2, 1)
    assert "milk" in result.state.near


def test_put_down_when_put_down_then_picked_up_again_there() -> None:
    w = holding_milk()
    assert w.step(Action(ActionType.PUT_DOWN, "Milk")).ok
    again = w.step(Action(ActionType.PICK_UP, "Milk"))
    assert again.ok and again.state.hand == "milk"


def test_put_down_when_robot_walks_away_then_go_to_finds_it_again() -> None:
    w = holding_milk()
    for _ in range(4):  # (1, 2), (2, 2), (3, 2), (4, 2)
        w.step(Action(ActionType.GO_TO, "Tea Bag"))
    assert w.step(Action(ActionType.PUT_DOWN)).ok
    cell = w.state().object("milk").cell
    assert cell is not None and dict(w.state().known)["milk"] == cell
    for _ in range(10):
        if "milk" in w.state().near:
            break
        assert w.step(Action(ActionType.GO_TO, "Milk")).ok
    assert "milk" in w.state().near
    assert w.step(Action(ActionType.PICK_UP, "Milk")).ok


def test_put_down_when_hand_empty_or_other_target_then_fails_and_changes_nothing() -> None:
    w = GridWorld(config())
    w.reset(0)
    empty = w.step(Action(ActionType.PUT_DOWN))
    assert not empty.ok and "nothing in the hand" in empty.message
    w.step(Action(ActionType.PICK_UP, "Milk"))
    other = w.step(Action(ActionType.PUT_DOWN, "Tea Bag"))
    assert not other.ok and "not in the robot's hand" in other.message
    assert other.state.hand == "milk"


def test_put_down_cell_when_first_free_cell_would_cut_the_corridor_then_the_next() -> None:
    # Robot at (2, 1) in a one-wide corridor with a side pocket at (2, 2): east (3, 1)
    # would cut off the rest of the corridor, so the pocket (south) is chosen.
    parsed = parse_map(
        """
        2 2 2 2 2 2
        2 0 9 0 0 2
        2 2 0 2 2 2
        2 2 2 2 2 2
        """
    )
    assert put_down_cell(parsed.grid, (2, 1), set()) == (2, 2)
    # Every neighbour taken: nowhere to put it.
    assert put_down_cell(parsed.grid, (2, 1), {(1, 1), (3, 1), (2, 2)}) is None


def test_put_down_cell_when_the_only_free_cell_is_the_way_out_then_none() -> None:
    # A dead end: putting the object on (2, 1) would wall the robot in at (1, 1).
    parsed = parse_map("2 2 2 2 2\n2 9 0 0 2\n2 2 2 2 2")
    assert put_down_cell(parsed.grid, (1, 1), set()) is None
    # One step out, either end may take it and the robot can still move (N, E first).
    assert put_down_cell(parsed.grid, (2, 1), set()) == (3, 1)


def test_put_down_cell_when_only_blocking_cells_are_free_then_one_that_leaves_a_way_out() -> None:
    # Robot at (2, 1) in a corridor: west (1, 1) and east (3, 1) both cut something off,
    # so the first of them that still leaves the robot a free neighbour is taken.
    parsed = parse_map("2 2 2 2 2 2\n2 0 9 0 0 2\n2 2 2 2 2 2")
    assert put_down_cell(parsed.grid, (2, 1), {(4, 1)}) in {(1, 1), (3, 1)}


def test_put_down_when_standing_in_a_doorway_then_steps_aside_first_and_is_never_walled_in() -> (
    None
):
    # The plate (fixed, 4) blocks the room side of the doorway (2, 1) the robot stands in;
    # the only free neighbour is the way out (3, 1), so the robot steps there first.
    text = "2 2 2 2 2 2\n2 4 9 0 0 2\n2 0 2 0 0 2\n2 0 0 0 0 2\n2 2 2 2 2 2"
    parsed = parse_map(text)
    assert parsed.robot is not None
    objects = (
        ObjectSpec("plate", "Plate", cell=parsed.markers["4"][0], marker="4", portable=False),
        ObjectSpec("milk", "Milk", cell=(3, 2), marker="5"),
    )
    w = GridWorld(WorldConfig(parsed.grid, (3, 1), objects))
    w.reset(0)
    assert w.step(Action(ActionType.PICK_UP, "Milk")).ok
    w.robot = (2, 1)  # back in the doorway, holding the milk
    stepped = w.step(Action(ActionType.PUT_DOWN))
    assert not stepped.ok and "stepped aside" in stepped.message
    assert stepped.state.robot == (3, 1) and stepped.state.hand == "milk"
    done = w.step(Action(ActionType.PUT_DOWN))
    assert done.ok and done.state.hand is None
    milk = done.state.object("milk").cell
    assert milk is not None and milk != (2, 1)  # the doorway stays open
    free = [c for c in neighbours4(done.state.robot) if not parsed.grid.is_wall(c)]
    assert any(c not in {milk, (1, 1)} for c in free)


TEA = [
    Behaviour(
        "Pick up Milk",
        ("Near Milk", "Hand Empty"),
        ("Have Milk", "Milk Checked"),
        ("Hand Empty",),
        {"type": "pick_up", "target": "Milk"},
    ),
    Behaviour("Put down Milk", ("Have Milk",), ("Hand Empty",), (), {"type": "put_down"}),
    Behaviour(
        "Go to Tea Bag",
        ("Tea Bag Found",),
        ("Near Tea Bag",),
        (),
        {"type": "go_to", "target": "Tea Bag"},
    ),
    Behaviour(
        "Pick up Tea Bag",
        ("Near Tea Bag", "Hand Empty"),
        ("Have Tea Bag",),
        ("Hand Empty",),
        {"type": "pick_up", "target": "Tea Bag"},
    ),
    Behaviour(
        "Add Tea Bag",
        ("Have Tea Bag", "Milk Checked"),
        ("Bagged",),
        (),
        {"type": "use", "target": "Tea Bag"},
    ),
]


def test_optimal_plan_when_hand_must_be_freed_then_put_down_is_planned() -> None:
    cfg = config()
    cells = {o.id: o.cell for o in cfg.objects if o.cell is not None}
    plan = optimal_plan(cfg, cells, TEA, [], ["Bagged"])
    # Pick up the milk (1); carry it three moves to (4, 1), next to the bag (the milk no
    # longer blocks (2, 1)); put it down (1): N is a wall, E the bag, S (4, 2) would cut
    # off (5, 2), so W (3, 1); pick up the bag (1), use it (1): 7.
    assert plan is not None
    assert plan.ticks == 7
    assert plan.steps == (
        "Pick up Milk",
        "Go to Tea Bag",
        "Put down Milk",
        "Pick up Tea Bag",
        "Add Tea Bag",
    )
    without = [b for b in TEA if b.name != "Put down Milk"]
    assert optimal_plan(cfg, cells, without, [], ["Bagged"]) is None


@given(
    walls=st.sets(st.tuples(st.integers(0, 5), st.integers(0, 4)), max_size=12),
    occupied=st.sets(st.tuples(st.integers(0, 5), st.integers(0, 4)), max_size=6),
    robot=st.tuples(st.integers(0, 5), st.integers(0, 4)),
)
def test_put_down_cell_when_any_map_then_a_free_floor_neighbour_or_none_at_a_dead_end(
    walls: set[tuple[int, int]],
    occupied: set[tuple[int, int]],
    robot: tuple[int, int],
) -> None:
    grid = GridMap(6, 5, frozenset(walls - {robot}))
    taken = occupied - {robot}
    cell = put_down_cell(grid, robot, taken)
    free = [c for c in neighbours4(robot) if not grid.is_wall(c) and c not in taken]
    if cell is None:
        assert len(free) <= 1  # nothing free, or only the robot's way out
    else:
        assert cell in free
