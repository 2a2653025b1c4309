"""The robot's memory map and path planning on it (§4.3.3.4, figure 4-18).

The robot senses only the cells around it (Chebyshev radius `sense_radius`, 1 = the
eight cells next to it) and remembers every cell it has sensed: unexplored (0),
explored floor (1), wall (2), and where it last saw each object. Paths are planned with
breadth-first search over remembered floor only: unknown cells are never assumed free
and object cells are never entered.

`Move to Unexplored` (the thesis' explore behaviour) heads for the closest *frontier*:
a remembered floor cell from which some unexplored cell would be sensed. Standing on a
frontier senses all its unexplored cells, so exploring ends; the map counts as explored
when no frontier is reachable. When the robot senses farther than it reads tags
(`sense_radius` > `tag_radius`), an object seen whose tag was never in reading range is
unexplored too: its tag may teach goals, so exploring also heads for the closest cell
within `tag_radius` of it (without this, a robot that sees the whole room from its door
called the map explored and never learned what the objects in it were for). A tag that
could not be read (corrupt content, table 3-1) makes its object unread again in the same
way (`read_again`), so the robot comes back to read it before it calls the map explored.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from app.sim.grid import Cell, GridMap, Legend, bfs_path, manhattan

_DIGITS = bytes.maketrans(bytes(range(10)), b"0123456789")


class RobotMemory:
    """What the robot knows of the world: the memory map and the objects it has seen."""

    def __init__(
        self, width: int, height: int, sense_radius: int = 1, tag_radius: int | None = None
    ) -> None:
        self.width = width
        self.height = height
        self.sense_radius = sense_radius
        self.tag_radius = tag_radius
        """None: every object seen counts as read (its tag was in range when it was seen)."""
        self.unread: set[str] = set()
        """Objects seen whose tag was never in reading range, or could not be read when it
        was (`read_again`; module docstring)."""
        self.terrain = [bytearray(width) for _ in range(height)]
        self.objects: dict[str, Cell] = {}
        """Object id → the cell it was last seen on (objects taken or used are forgotten)."""
        self.unknown = width * height
        self._frontier: tuple[tuple[object, ...], list[Cell] | None] | None = None
        """`path_to_frontier`'s last (key, answer)."""
        self._unexplored_sums: tuple[int, list[list[int]]] | None = None
        """(`unknown` it was made at, 2-D prefix sums of unexplored cells), for `is_frontier`."""
        self.floor: set[Cell] = set()
        """The remembered floor cells (`Legend.EXPLORED`), kept as cells are sensed."""
        self._free: tuple[tuple[int, frozenset[Cell]], Callable[[Cell], bool]] | None = None
        """`passable()`'s last ((unknown, object cells), predicate)."""

    # --- sensing -----------------------------------------------------------------------

    def sense(
        self,
        grid: GridMap,
        robot: Cell,
        on_floor: Mapping[Cell, str],
        missed: Callable[[str], bool] | None = None,
    ) -> list[str]:
        """Record every cell within `sense_radius` of `robot`; return object ids newly seen.

        `on_floor` maps cells to the object standing there in the true world. `missed(obj)`
        (injected detection faults) is asked for each object that would be newly seen; when
        it says yes, neither the object nor its cell is recorded this time.
        """
        seen: list[str] = []
        for cell in grid.around(robot, self.sense_radius):
            x, y = cell
            obj = on_floor.get(cell)
            if missed is not None and obj is not None and self.objects.get(obj) != cell:
                if missed(obj):
                    continue
            value = Legend.WALL if cell in grid.walls else Legend.EXPLORED
            if self.terrain[y][x] == Legend.UNEXPLORED:
                self.unknown -= 1
                if value == Legend.EXPLORED:
                    self.floor.add(cell)
            self.terrain[y][x] = value
            if obj is not None and self.objects.get(obj) != cell:
                if obj not in self.objects and self.tag_radius is not None:
                    self.unread.add(obj)
                self.objects[obj] = cell
                seen.append(obj)
        return seen

    def tags_in_range(self, objects: Iterable[str]) -> None:
        """These objects' tags are in reading range now: they are unread no more."""
        self.unread.difference_update(objects)

    def read_again(self, obj: str) -> None:
        """The object's tag could not be read: it is unread again, so exploring goes back
        within reading range of it (`path_to_frontier`) until it is read."""
        if obj in self.objects:
            self.unread.add(obj)

    def forget(self, obj: str) -> None:
        """The object left the floor (picked up or used up): its cell is floor again."""
        self.objects.pop(obj, None)
        self.unread.discard(obj)

    def place(self, obj: str, cell: Cell) -> None:
        """The robot itself put an object on a cell, so it knows where it is."""
        self.objects[obj] = cell

    # --- queries -----------------------------------------------------------------------

    def value(self, cell: Cell) -> int:
        x, y = cell
        if not (0 <= x < self.width and 0 <= y < self.height):
            return int(Legend.WALL)
        return self.terrain[y][x]

    def _occupied(self) -> set[Cell]:
        return set(self.objects.values())

    def passable(self, occupied: set[Cell] | None = None) -> Callable[[Cell], bool]:
        """Predicate: remembered floor without a remembered object on it.

        Without `occupied`, a set look-up in the free floor cells, made again only when
        the memory changed (key as in `path_to_frontier`): a breadth-first search asks it
        for every cell it reaches, several searches a tick.
        """
        if occupied is None:
            key = (self.unknown, frozenset(self.objects.values()))
            if self._free is None or self._free[0] != key:
                self._free = (key, frozenset(self.floor - key[1]).__contains__)
            return self._free[1]

        def ok(cell: Cell) -> bool:
            return self.value(cell) == Legend.EXPLORED and cell not in occupied

        return ok

    def is_frontier(self, cell: Cell) -> bool:
        """A remembered floor cell with an unexplored cell within the sensing radius.

        Counted in O(1) from prefix sums of the unexplored cells, made again only when
        the memory changed: sensing only ever turns unexplored cells into known ones, so
        the number of unknown cells tells the terrain.
        """
        sums = self._unexplored_sums
        if sums is None or sums[0] != self.unknown:
            sums = self._unexplored_sums = (self.unknown, self._prefix_sums())
        table = sums[1]
        r = self.sense_radius
        x0, y0 = cell
        left, right = max(0, x0 - r), min(self.width, x0 + r + 1)
        top, bottom = max(0, y0 - r), min(self.height, y0 + r + 1)
        if left >= right or top >= bottom:
            return False
        count = table[bottom][right] - table[top][right] - table[bottom][left] + table[top][left]
        return count > 0

    def _prefix_sums(self) -> list[list[int]]:
        """table[y][x] = number of unexplored cells in rows < y and columns < x."""
        unexplored = Legend.UNEXPLORED
        table = [[0] * (self.width + 1)]
        for row in self.terrain:
            above = table[-1]
            out = [0]
            running = 0
            for x, value in enumerate(row):
                running += value == unexplored
                out.append(above[x + 1] + running)
            table.append(out)
        return table

    def path_to_frontier(self, start: Cell) -> list[Cell] | None:
        """Path to the closest reachable frontier (None when the map is explored).

        The last answer is kept: each tick asks from the same cell on the same memory up to
        three times (the state after the move, the next tick's state, an explore step).
        Its key is complete: sensed cells only ever get more, so the number of unknown
        cells tells the terrain, and the objects' cells tell what is blocked.
        """
        if self.unknown == 0 and not self.unread:
            return None
        key = (start, self.unknown, frozenset(self.objects.values()), frozenset(self.unread))
        if self._frontier is None or self._frontier[0] != key:
            goal = self.is_frontier
            if self.unread:
                radius = self.sense_radius if self.tag_radius is None else self.tag_radius
                unread = [self.objects[o] for o in self.unread]

                def goal(cell: Cell) -> bool:
                    return self.is_frontier(cell) or any(
                        max(abs(cell[0] - x), abs(cell[1] - y)) <= radius for x, y in unread
                    )

            self._frontier = (key, bfs_path(start, goal, self.passable()))
        path = self._frontier[1]
        return list(path) if path is not None else None

    def path_to_object(self, start: Cell, obj: str, near_radius: int = 1) -> list[Cell] | None:
        """Path to the closest remembered floor cell within `near_radius` (Manhattan) of `obj`.

        [] when already there, None when the object is unknown or no path is known.
        """
        target = self.objects.get(obj)
        if target is None:
            return None
        if manhattan(start, target) <= near_radius:
            return []

        def near(cell: Cell) -> bool:
            return manhattan(cell, target) <= near_radius

        return bfs_path(start, near, self.passable())

    def rows(self, markers: Mapping[str, str], robot: Cell | None = None) -> list[str]:
        """The memory map as strings of the legend's digits (figure 4-18).

        Objects show their marker (`markers`: object id → one character, default 3) and
        the robot shows as 9.
        """
        rows = self._terrain_rows()
        drawn: dict[int, dict[int, str]] = {}
        for obj, (x, y) in self.objects.items():
            drawn.setdefault(y, {})[x] = markers.get(obj, str(int(Legend.OBJECT)))
        if robot is not None:
            drawn.setdefault(robot[1], {})[robot[0]] = str(int(Legend.ROBOT))
        for y, cells in drawn.items():  # only the rows with an object or the robot
            row = list(rows[y])
            for x, char in cells.items():
                row[x] = char
            rows[y] = "".join(row)
        return rows

    def _terrain_rows(self) -> list[str]:
        """Every cell holds a legend value, 0 to 9: one digit each."""
        return [row.translate(_DIGITS).decode("ascii") for row in self.terrain]

    # --- snapshots ---------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        return {
            "terrain": self._terrain_rows(),
            "objects": {k: list(v) for k, v in self.objects.items()},
            "unread": sorted(self.unread),
        }

    @classmethod
    def from_data(
        cls, data: Mapping[str, Any], sense_radius: int, tag_radius: int | None = None
    ) -> RobotMemory:
        rows: list[str] = list(data["terrain"])
        memory = cls(len(rows[0]), len(rows), sense_radius, tag_radius)
        memory.unread = set(data.get("unread", ()))
        memory.terrain = [bytearray(int(c) for c in row) for row in rows]
        memory.unknown = sum(row.count(Legend.UNEXPLORED) for row in memory.terrain)
        memory.floor = {
            (x, y)
            for y, row in enumerate(memory.terrain)
            for x, value in enumerate(row)
            if value == Legend.EXPLORED
        }
        memory.objects = {k: (int(v[0]), int(v[1])) for k, v in dict(data["objects"]).items()}
        return memory


def cells(data: Iterable[Iterable[int]]) -> tuple[Cell, ...]:
    """JSON lists back to cells."""
    out: list[Cell] = []
    for item in data:
        x, y = item
        out.append((int(x), int(y)))
    return tuple(out)
