"""The grid world of §4.3.3.4 and §5.1: a Gym-shaped simulator with plain-data results.

`GridWorld(config).reset(seed) -> State` places the objects (randomly by seed where the
scenario asks for it) and `step(action) -> StepResult` advances one tick. Every random
choice goes through the one `random.Random` seeded in `reset`, so the same scenario,
seed and actions give the same run.

The conditions of the thesis' simulator (§4.3.3.4):
- movement: one cell per tick, to one of the four neighbours;
- sensors: only the cells around the robot (`sense_radius`, default 1);
- memory: every sensed cell is remembered (`app.sim.robot.RobotMemory`, figure 4-18).

Actions are data (`Action`), declared on behaviours, so no code travels on a tag:
explore (one step towards the closest unexplored area), go to an object (one step along
the path planned on the memory map), pick up an adjacent object (one hand, §4.3.3.2),
use the held object (or an adjacent one; it is used up and leaves the world), put down the
held object on a free neighbouring cell (`put_down_cell` says which), and wait (for
behaviours whose only effects are their add and delete lists). An action that cannot
be carried out fails with a readable message and changes nothing but the tick.

Objects block movement: the robot stands next to an object to be near it, pick it up or
use it. "Near" is Manhattan distance ≤ `near_radius` (default 1, the four cells from
which it could reach out); sensing and tag reading use the square ring of Chebyshev
radius `sense_radius` / `tag_radius`.
"""

from __future__ import annotations

import random
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any

from app.sim.faults import FaultInjector, FaultRates
from app.sim.grid import (
    Cell,
    GridMap,
    bfs_distances,
    chebyshev,
    connected,
    manhattan,
    neighbours4,
)
from app.sim.robot import RobotMemory

MAX_PLACEMENT_ATTEMPTS = 2000


class ActionType(StrEnum):
    """What a behaviour makes the robot do in the grid world."""

    EXPLORE = "explore"
    """One step towards the closest reachable unexplored area (`Move to Unexplored`)."""
    GO_TO = "go_to"
    """One step along the path planned on the memory map to a cell next to the target."""
    PICK_UP = "pick_up"
    """Take the adjacent target into the robot's single hand."""
    USE = "use"
    """Use up the target: the held object, or an adjacent one; it leaves the world."""
    PUT_DOWN = "put_down"
    """Put the held object (the target, when named) on a free neighbouring cell, where it
    stays and the robot remembers it (`put_down_cell`)."""
    WAIT = "wait"
    """Stay; the behaviour's effects are its add and delete lists only."""


@dataclass(frozen=True)
class Action:
    """An action as data: a type and, for object actions, the target's id or name."""

    type: ActionType
    target: str | None = None

    @classmethod
    def from_data(cls, data: Mapping[str, Any] | None) -> Action:
        """Parse ``{"type": "go_to", "target": "Eggs"}``; None means wait.

        Raises ValueError for an unknown type or a missing target.
        """
        if data is None:
            return cls(ActionType.WAIT)
        raw = data.get("type")
        try:
            kind = ActionType(str(raw))
        except ValueError:
            allowed = ", ".join(t.value for t in ActionType)
            raise ValueError(f"unknown action type {raw!r} (allowed: {allowed})") from None
        target = data.get("target")
        if target is not None and not isinstance(target, str):
            raise ValueError("action target must be a string")
        if kind in (ActionType.GO_TO, ActionType.PICK_UP) and not target:
            raise ValueError(f"action {kind.value!r} needs a target")
        return cls(kind, target or None)

    def as_dict(self) -> dict[str, Any]:
        return {"type": self.type.value, "target": self.target}


@dataclass(frozen=True)
class ObjectSpec:
    """An object of the world as the scenario defines it."""

    id: str
    name: str
    kind: str = "object"
    cell: Cell | None = None
    """Where it stands; None means it must be placed at random."""
    portable: bool = True
    marker: str = "3"
    """Its character on the memory map (the thesis' 4–8)."""
    random: bool = False
    """Placed at random by seed (the thesis: "each object was randomly placed")."""
    region: tuple[int, int, int, int] | None = None
    """Random placement only inside x0 ≤ x ≤ x1, y0 ≤ y ≤ y1."""
    tag: Any = None
    """The wireless tag's raw content (JSON data or text); the simulator never reads it."""


@dataclass(frozen=True)
class WorldConfig:
    """Everything the simulator needs: the true map, the robot's start and the objects."""

    grid: GridMap
    robot: Cell
    objects: tuple[ObjectSpec, ...]
    sense_radius: int = 1
    tag_radius: int = 1
    near_radius: int = 1
    spacing: int = 2
    """Randomly placed objects keep at least this Chebyshev distance from every other
    object and from the robot's start, so each can be approached."""


@dataclass(frozen=True)
class ObjectState:
    """An object now: on the floor at `cell`, in the robot's hand, or used up."""

    id: str
    name: str
    kind: str
    cell: Cell | None
    held: bool = False
    used: bool = False

    @property
    def on_floor(self) -> bool:
        return self.cell is not None


@dataclass(frozen=True)
class State:
    """What the world looks like after a tick, including what the robot knows of it."""

    tick: int
    robot: Cell
    hand: str | None
    objects: tuple[ObjectState, ...]
    known: tuple[tuple[str, Cell], ...]
    """Objects the robot remembers on the floor, with their cells."""
    near: frozenset[str]
    """Objects on the floor within `near_radius` of the robot."""
    in_tag_range: tuple[str, ...]
    """Objects whose tags are in reading range (on the floor within `tag_radius`, or held)."""
    unexplored: bool
    """Whether a reachable unexplored area remains on the memory map."""
    path: tuple[Cell, ...] = ()
    """The rest of the path planned by the last move (empty when none)."""
    seen: tuple[str, ...] = ()
    """Objects seen for the first time (or at a new cell) this tick."""
    explored_cells: int = 0

    def object(self, obj: str) -> ObjectState:
        for o in self.objects:
            if o.id == obj:
                return o
        raise KeyError(obj)


@dataclass(frozen=True)
class StepResult:
    """The outcome of one `step`."""

    state: State
    action: Action
    ok: bool
    message: str = ""
    moved: bool = False
    used: str | None = None
    """The object used up by this step, if any."""


@dataclass
class _Obj:
    spec: ObjectSpec
    start: Cell
    cell: Cell | None
    held: bool = False
    used: bool = False


class GridWorld:
    """The simulated environment: true map, objects, the robot, its hand and its memory."""

    def __init__(self, config: WorldConfig, faults: FaultRates | None = None) -> None:
        self.config = config
        self.fault_rates = faults or FaultRates()
        self.faults = FaultInjector(self.fault_rates)
        """Injected faults (table 3-1), a stream of their own seeded in `reset`."""
        ids = [o.id for o in config.objects]
        if len(set(ids)) != len(ids):
            raise ValueError("object ids must be unique")
        self.grid = config.grid
        self.rng = random.Random(0)
        self.tick = 0
        self.robot = config.robot
        self.hand: str | None = None
        self.objects: dict[str, _Obj] = {}
        self.memory = self._new_memory()
        self.path: tuple[Cell, ...] = ()
        self._seen: tuple[str, ...] = ()

    # --- gym-shaped interface ------------------------------------------------------------

    def reset(self, seed: int) -> State:
        """Place the objects (random ones by `seed`), put the robot at its start, sense."""
        self.rng = random.Random(seed)
        self.faults = FaultInjector(self.fault_rates, seed)
        self.tick = 0
        self.robot = self.config.robot
        self.hand = None
        self.path = ()
        cells = self._place_objects()
        self.objects = {
            o.id: _Obj(spec=o, start=cells[o.id], cell=cells[o.id]) for o in self.config.objects
        }
        self.memory = self._new_memory()
        self._seen = self._sense()
        return self.state()

    def step(self, action: Action, *, fault: bool = False) -> StepResult:
        """Carry out `action` for one tick, then sense the cells around the robot.

        With `fault` (an injected action failure) the action is not carried out: the tick
        passes, the robot senses, and the step fails.
        """
        self.tick += 1
        if fault:
            self.path = ()
            ok, message, moved, used = False, "injected fault: the action failed", False, None
        else:
            ok, message, moved, used = self._act(action)
        self._seen = self._sense()
        return StepResult(self.state(), action, ok, message, moved, used)

    def _tag_radius(self) -> int | None:
        """The memory's tag radius: None when every object seen has its tag in range."""
        radius = self.config.tag_radius
        return radius if radius < self.config.sense_radius else None

    def _new_memory(self) -> RobotMemory:
        config = self.config
        return RobotMemory(
            self.grid.width, self.grid.height, config.sense_radius, self._tag_radius()
        )

    def _sense(self) -> tuple[str, ...]:
        missed = self.faults.detection_fails if self.fault_rates.detection_failure > 0 else None
        seen = tuple(self.memory.sense(self.grid, self.robot, self._on_floor(), missed))
        if self.memory.unread:
            self.memory.tags_in_range(self._in_tag_range())
        return seen

    def _in_tag_range(self) -> tuple[str, ...]:
        return tuple(
            o.spec.id
            for o in self.objects.values()
            if o.held
            or (o.cell is not None and chebyshev(o.cell, self.robot) <= self.config.tag_radius)
        )

    def state(self) -> State:
        """The current state as plain frozen data."""
        objects = tuple(
            ObjectState(o.spec.id, o.spec.name, o.spec.kind, o.cell, o.held, o.used)
            for o in self.objects.values()
        )
        near = frozenset(
            o.spec.id
            for o in self.objects.values()
            if o.cell is not None and manhattan(o.cell, self.robot) <= self.config.near_radius
        )
        in_range = self._in_tag_range()
        return State(
            tick=self.tick,
            robot=self.robot,
            hand=self.hand,
            objects=objects,
            known=tuple(self.memory.objects.items()),
            near=near,
            in_tag_range=in_range,
            unexplored=self.memory.path_to_frontier(self.robot) is not None,
            path=self.path,
            seen=self._seen,
            explored_cells=self.grid.width * self.grid.height - self.memory.unknown,
        )

    # --- objects -------------------------------------------------------------------------

    def resolve(self, target: str) -> list[str]:
        """Object ids matching `target` by id, else by name (normalised)."""
        if target in self.objects:
            return [target]
        key = _key(target)
        return [i for i, o in self.objects.items() if _key(o.spec.name) == key]

    def respawn(self, ids: Iterable[str]) -> list[str]:
        """Put used-up objects back at their start cells (restarting a goal, §5.1.3).

        When the start cell is taken, the nearest free cell is used. Returns the ids put back.
        """
        back: list[str] = []
        for obj_id in ids:
            obj = self.objects.get(obj_id)
            if obj is None or not obj.used:
                continue
            cell = self._free_cell_near(obj.start)
            if cell is None:
                continue
            obj.cell, obj.used, obj.held = cell, False, False
            back.append(obj_id)
        self._seen = self._sense()
        return back

    def tag(self, obj: str) -> Any:
        """The raw wireless-tag content of an object (None when it has no tag)."""
        return self.objects[obj].spec.tag

    def read_again(self, obj: str) -> None:
        """The robot could not read the object's tag: exploring is not over until it has
        been within reading range of it again (`RobotMemory.read_again`)."""
        self.memory.read_again(obj)

    def markers(self) -> dict[str, str]:
        return {i: o.spec.marker for i, o in self.objects.items()}

    def _on_floor(self) -> dict[Cell, str]:
        return {o.cell: i for i, o in self.objects.items() if o.cell is not None}

    def _occupied(self) -> set[Cell]:
        return {o.cell for o in self.objects.values() if o.cell is not None}

    def _free_cell_near(self, start: Cell) -> Cell | None:
        taken = self._occupied() | {self.robot}
        for cell in sorted(self.grid.floor(), key=lambda c: (manhattan(c, start), c[1], c[0])):
            if cell not in taken:
                return cell
        return None

    # --- actions -------------------------------------------------------------------------

    def _act(self, action: Action) -> tuple[bool, str, bool, str | None]:
        if action.type is ActionType.WAIT:
            self.path = ()
            return True, "", False, None
        if action.type is ActionType.EXPLORE:
            path = self.memory.path_to_frontier(self.robot)
            if path is None:
                self.path = ()
                return False, "no reachable unexplored area left", False, None
            return self._follow(path)
        if action.type is ActionType.PUT_DOWN:
            return self._put_down(action.target)
        assert action.target is not None or action.type is ActionType.USE
        if action.type is ActionType.GO_TO:
            return self._go_to(str(action.target))
        if action.type is ActionType.PICK_UP:
            return self._pick_up(str(action.target))
        return self._use(action.target)

    def _follow(self, path: list[Cell]) -> tuple[bool, str, bool, str | None]:
        if not path:
            self.path = ()
            return True, "already there", False, None
        self.robot = path[0]
        self.path = tuple(path[1:])
        return True, "", True, None

    def _go_to(self, target: str) -> tuple[bool, str, bool, str | None]:
        candidates = self.resolve(target)
        if not candidates:
            self.path = ()
            return False, f"no object called {target!r}", False, None
        if self.hand in candidates:
            self.path = ()
            return False, f"{target} is in the robot's hand", False, None
        best: list[Cell] | None = None
        for obj in candidates:
            path = self.memory.path_to_object(self.robot, obj, self.config.near_radius)
            if path is not None and (best is None or len(path) < len(best)):
                best = path
        if best is None:
            self.path = ()
            known = any(obj in self.memory.objects for obj in candidates)
            reason = "no known path" if known else "its position is not known"
            return False, f"cannot go to {target}: {reason}", False, None
        return self._follow(best)

    def _adjacent(self, target: str) -> list[str]:
        return [
            i
            for i in self.resolve(target)
            if (cell := self.objects[i].cell) is not None
            and manhattan(cell, self.robot) <= self.config.near_radius
        ]

    def _pick_up(self, target: str) -> tuple[bool, str, bool, str | None]:
        self.path = ()
        if self.hand is not None:
            return False, f"cannot pick up {target}: the hand is full", False, None
        near = self._adjacent(target)
        if not near:
            return False, f"cannot pick up {target}: not next to it", False, None
        obj = self.objects[near[0]]
        if not obj.spec.portable:
            return False, f"cannot pick up {target}: it cannot be carried", False, None
        obj.cell, obj.held = None, True
        self.hand = obj.spec.id
        self.memory.forget(obj.spec.id)
        return True, "", False, None

    def _use(self, target: str | None) -> tuple[bool, str, bool, str | None]:
        self.path = ()
        if target is None:
            if self.hand is None:
                return False, "nothing in the hand to use", False, None
            chosen = self.hand
        elif self.hand is not None and self.hand in self.resolve(target):
            chosen = self.hand
        else:
            near = self._adjacent(target)
            if not near:
                return False, f"cannot use {target}: neither held nor next to it", False, None
            chosen = near[0]
        obj = self.objects[chosen]
        if obj.held:
            self.hand = None
        obj.cell, obj.held, obj.used = None, False, True
        self.memory.forget(chosen)
        return True, "", False, chosen

    def _put_down(self, target: str | None) -> tuple[bool, str, bool, str | None]:
        self.path = ()
        if self.hand is None:
            return False, "nothing in the hand to put down", False, None
        if target is not None and self.hand not in self.resolve(target):
            return False, f"cannot put down {target}: it is not in the robot's hand", False, None
        occupied = self._occupied()
        cell = put_down_cell(self.grid, self.robot, occupied)
        if cell is None:
            way_out = next(
                (
                    c
                    for c in neighbours4(self.robot)
                    if not self.grid.is_wall(c) and c not in occupied
                ),
                None,
            )
            if way_out is None:
                return False, "cannot put down: no free cell next to the robot", False, None
            # The only free neighbour is the way out: step there and put down next tick.
            self.robot = way_out
            return (
                False,
                "no room to put down here without walling the robot in: stepped aside",
                True,
                None,
            )
        obj = self.objects[self.hand]
        obj.cell, obj.held = cell, False
        self.hand = None
        self.memory.place(obj.spec.id, cell)
        return True, "", False, None

    # --- placement -----------------------------------------------------------------------

    def _place_objects(self) -> dict[str, Cell]:
        cells: dict[str, Cell] = {
            o.id: o.cell for o in self.config.objects if not o.random and o.cell is not None
        }
        loose = [o for o in self.config.objects if o.random or o.cell is None]
        if not loose:
            return cells
        reachable = self._reachable_floor()
        floor = [c for c in self.grid.floor() if c != self.config.robot and c in reachable]
        for _ in range(MAX_PLACEMENT_ATTEMPTS):
            trial = dict(cells)
            for obj in loose:
                options = [
                    c
                    for c in floor
                    if _inside(c, obj.region)
                    and chebyshev(c, self.config.robot) >= self.config.spacing
                    and all(chebyshev(c, other) >= self.config.spacing for other in trial.values())
                ]
                if not options:
                    break
                trial[obj.id] = options[self.rng.randrange(len(options))]
            else:
                if self._placement_ok(trial, reachable):
                    return trial
        raise ValueError(
            "could not place the objects: the map has too little free floor that the robot "
            f"can reach ({len(floor)} cells) for {len(loose)} objects at spacing "
            f"{self.config.spacing}, each keeping a free neighbour and every cell reachable"
        )

    def _reachable_floor(self) -> frozenset[Cell]:
        """The floor the robot can reach on the empty map (a sealed room is not in it)."""
        grid = self.grid
        return frozenset(
            bfs_distances(self.config.robot, lambda c: grid.in_bounds(c) and not grid.is_wall(c))
        )

    def _placement_ok(self, cells: Mapping[str, Cell], reachable: frozenset[Cell]) -> bool:
        """Every cell of `reachable` (the floor the robot reaches on the empty map) stays
        reachable, and every object keeps a free neighbour. Random objects go only where
        the robot can reach (`_place_objects`); one the scenario puts in a sealed room
        stays there."""
        occupied = set(cells.values())

        def free(cell: Cell) -> bool:
            return not self.grid.is_wall(cell) and cell not in occupied

        floor = [c for c in reachable if c not in occupied]
        if not connected([self.config.robot, *floor], free):
            return False
        return all(any(free(n) for n in neighbours4(c)) for c in occupied)

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        """Everything needed to continue exactly (JSON-ready)."""
        version, internal, gauss = self.rng.getstate()
        return {
            "tick": self.tick,
            "robot": list(self.robot),
            "hand": self.hand,
            "path": [list(c) for c in self.path],
            "seen": list(self._seen),
            "objects": {
                i: {
                    "start": list(o.start),
                    "cell": list(o.cell) if o.cell is not None else None,
                    "held": o.held,
                    "used": o.used,
                }
                for i, o in self.objects.items()
            },
            "memory": self.memory.to_data(),
            "rng": [version, list(internal), gauss],
            "faults": self.faults.to_data(),
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        """Restore what `to_data` saved (onto a world built from the same config)."""
        self.tick = int(data["tick"])
        self.robot = (int(data["robot"][0]), int(data["robot"][1]))
        self.hand = data["hand"]
        self.path = tuple((int(c[0]), int(c[1])) for c in data["path"])
        self._seen = tuple(data["seen"])
        specs = {o.id: o for o in self.config.objects}
        self.objects = {}
        for obj_id, item in dict(data["objects"]).items():
            cell = item["cell"]
            self.objects[obj_id] = _Obj(
                spec=specs[obj_id],
                start=(int(item["start"][0]), int(item["start"][1])),
                cell=(int(cell[0]), int(cell[1])) if cell is not None else None,
                held=bool(item["held"]),
                used=bool(item["used"]),
            )
        self.memory = RobotMemory.from_data(
            data["memory"], self.config.sense_radius, self._tag_radius()
        )
        version, internal, gauss = data["rng"]
        self.rng.setstate((int(version), tuple(int(v) for v in internal), gauss))
        if "faults" in data:
            self.faults.load_data(data["faults"])

    def with_objects(self, cells: Mapping[str, Cell]) -> WorldConfig:
        """This world's config with the objects fixed at `cells` (the omniscient planner's view)."""
        objects = tuple(
            replace(o, cell=cells.get(o.id, o.cell), random=False) for o in self.config.objects
        )
        return replace(self.config, objects=objects)


def put_down_cell(grid: GridMap, robot: Cell, occupied: Collection[Cell]) -> Cell | None:
    """Where a put-down object goes: the first of the robot's neighbours N, E, S, W that
    is floor and free, and whose blocking keeps every other free floor cell reachable from
    the robot and leaves every object a free neighbour (the placement rule); else the first
    free one that still leaves the robot a free neighbour (a dead end, but the robot can
    move on); None when there is no such cell: every neighbour is taken, or the only free
    one is the robot's way out (putting the object there would wall the robot in).

    The same rule serves the simulator and the omniscient planner, so both agree.
    """
    free = [c for c in neighbours4(robot) if not grid.is_wall(c) and c not in occupied]
    for cell in free:
        blocked = {*occupied, cell}

        def passable(c: Cell, blocked: set[Cell] = blocked) -> bool:
            return not grid.is_wall(c) and c not in blocked

        rest = [c for c in grid.floor() if c not in blocked]
        reachable = connected([robot, *rest], passable)
        if reachable and all(any(passable(n) for n in neighbours4(o)) for o in blocked):
            return cell
    return next((cell for cell in free if any(c != cell for c in free)), None)


def _key(name: str) -> str:
    """The same normal form as `app.engine.model.normalise` (kept local: the simulator
    depends on nothing but the standard library)."""
    return " ".join(name.split()).casefold()


def _inside(cell: Cell, region: tuple[int, int, int, int] | None) -> bool:
    if region is None:
        return True
    x0, y0, x1, y1 = region
    return x0 <= cell[0] <= x1 and y0 <= cell[1] <= y1
