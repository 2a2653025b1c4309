"""Map parsing and breadth-first search (app.sim.grid)."""

from __future__ import annotations

import pytest

from app.agent.world_spec import WorldSpec
from app.sim.grid import bfs_path, connected, parse_map

SMALL = """
2 2 2 2 2
2 9 0 4 2
2 0 2 1 2
2 2 2 2 2
"""


def test_parse_map_when_digits_with_spaces_then_walls_robot_and_markers_found() -> None:
    parsed = parse_map(SMALL)
    assert (parsed.grid.width, parsed.grid.height) == (5, 4)
    assert parsed.robot == (1, 1)
    assert parsed.markers == {"4": ((3, 1),)}
    assert parsed.grid.is_wall((2, 2))
    assert not parsed.grid.is_wall((3, 2))
    assert parsed.grid.is_wall((-1, 0))  # outside the map


def test_parse_map_when_characters_then_same_legend_as_digits() -> None:
    parsed = parse_map("#####\n#R.K#\n#####", object_markers="K")
    assert parsed.robot == (1, 1)
    assert parsed.markers == {"K": ((3, 1),)}
    assert len(parsed.grid.walls) == 12


def test_parse_map_when_row_is_ragged_then_error_names_the_row() -> None:
    with pytest.raises(ValueError, match="row 2 has 3 cells, expected 4"):
        parse_map("2222\n290\n2222")


def test_parse_map_when_unknown_cell_then_error_names_it() -> None:
    with pytest.raises(ValueError, match="unknown cell 'x'"):
        parse_map("222\n2x2\n222")


def test_parse_map_when_two_robots_then_error() -> None:
    with pytest.raises(ValueError, match="a second robot"):
        parse_map("2222\n2992\n2222")


def test_bfs_path_when_goal_reachable_then_shortest_path_excluding_start() -> None:
    grid = parse_map(SMALL).grid

    def free(c: tuple[int, int]) -> bool:
        return not grid.is_wall(c)

    assert bfs_path((1, 1), {(3, 2)}, free) == [(2, 1), (3, 1), (3, 2)]
    assert bfs_path((1, 1), {(1, 1)}, free) == []
    assert bfs_path((1, 1), {(2, 2)}, free) is None  # a wall is never reached


def test_builtin_map_when_parsed_then_two_rooms_above_a_corridor_and_all_floor_connected() -> None:
    spec = WorldSpec.model_validate(
        {
            "map": "fig-4-17",
            "objects": [
                {"id": i, "name": i, "marker": m}
                for i, m in [("s", "4"), ("e", "5"), ("f", "6"), ("b", "7"), ("k", "8")]
            ],
        }
    )
    parsed = parse_map(spec.map_text())
    grid = parsed.grid
    assert (grid.width, grid.height) == (21, 15)
    assert parsed.robot is not None and parsed.robot[0] > 10  # the robot starts in the right room
    assert parsed.markers["8"][0][0] < 10  # the kitchen (oven) is in the left room
    assert all(grid.is_wall((10, y)) for y in range(1, 9))  # the wall between the rooms
    assert connected(grid.floor(), lambda c: not grid.is_wall(c))


def test_is_frontier_when_memory_grows_then_counts_follow_the_terrain() -> None:
    # the O(1) frontier test (prefix sums, made again when `unknown` changes) agrees
    # with a scan of the sensing window, before and after sensing more cells
    from app.sim.grid import GridMap, Legend
    from app.sim.robot import RobotMemory

    grid = GridMap(width=7, height=5, walls=frozenset({(3, 2)}))
    memory = RobotMemory(7, 5, sense_radius=1)

    def scanned(cell: tuple[int, int]) -> bool:
        x0, y0 = cell
        return any(
            memory.terrain[y][x] == Legend.UNEXPLORED
            for y in range(max(0, y0 - 1), min(5, y0 + 2))
            for x in range(max(0, x0 - 1), min(7, x0 + 2))
        )

    cells = [(x, y) for y in range(5) for x in range(7)]
    for robot in [(1, 1), (2, 1), (4, 2), (5, 3), (6, 4)]:
        memory.sense(grid, robot, {})
        assert [memory.is_frontier(c) for c in cells] == [scanned(c) for c in cells]
