"""The memory map's rows (figure 4-18): one legend digit per cell, objects drawn with
their marker, the robot as 9 over everything, and the snapshot's terrain rows."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from app.sim.grid import Legend
from app.sim.robot import RobotMemory

SIZE = st.tuples(st.integers(1, 7), st.integers(1, 7))
STORED = [Legend.UNEXPLORED, Legend.EXPLORED, Legend.WALL]


@st.composite
def memories(draw: st.DrawFn) -> tuple[RobotMemory, dict[str, str], tuple[int, int] | None]:
    width, height = draw(SIZE)
    memory = RobotMemory(width, height)
    cells = [(x, y) for y in range(height) for x in range(width)]
    for x, y in cells:
        memory.terrain[y][x] = draw(st.sampled_from(STORED))
    for index in range(draw(st.integers(0, 4))):
        memory.objects[f"o{index}"] = draw(st.sampled_from(cells))
    markers = {f"o{i}": draw(st.sampled_from("45678")) for i in range(draw(st.integers(0, 4)))}
    robot = draw(st.none() | st.sampled_from(cells))
    return memory, markers, robot


def test_rows_of_a_small_map_by_hand() -> None:
    memory = RobotMemory(3, 2)
    memory.terrain[0][:] = bytes([2, 1, 0])
    memory.terrain[1][:] = bytes([1, 1, 2])
    memory.objects = {"cup": (1, 1), "box": (2, 0)}
    assert memory.rows({"cup": "5"}, robot=(0, 1)) == ["213", "952"]
    assert memory.rows({}) == ["213", "132"]
    assert memory.to_data()["terrain"] == ["210", "112"]


@given(memories())
def test_rows_are_the_legend_digit_of_every_cell_with_objects_and_robot_drawn(
    case: tuple[RobotMemory, dict[str, str], tuple[int, int] | None],
) -> None:
    memory, markers, robot = case
    expected = [[str(int(v)) for v in row] for row in memory.terrain]
    for obj, (x, y) in memory.objects.items():
        expected[y][x] = markers.get(obj, "3")
    if robot is not None:
        expected[robot[1]][robot[0]] = "9"
    assert memory.rows(markers, robot) == ["".join(row) for row in expected]
    terrain = memory.to_data()["terrain"]
    assert terrain == ["".join(str(v) for v in row) for row in memory.terrain]
    assert RobotMemory.from_data(memory.to_data(), 1).terrain == memory.terrain
