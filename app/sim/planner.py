"""The omniscient planner: the fewest ticks any robot could need for a scenario's goals.

It knows the true map and where every object is, and knows every behaviour (those the
robot starts with and those on every tag), so it never explores. It searches, with
Dijkstra's algorithm, over states (robot cell, held object, objects used up, true internal
propositions) using the same rules as the simulator and the agent:

- a behaviour can run when its preconditions hold in the state, sensed propositions
  derived exactly as `app.sim.perception` does (every object on the floor is found);
- a `go_to` costs one tick per move: the planner jumps to each floor cell next to the
  target at its breadth-first distance (objects on the floor block movement);
- every other action (pick up, use, put down, wait) costs one tick; the behaviour's add
  and delete lists change the internal propositions (sensed ones are decided by the world);
- put down leaves the held object on the cell `app.sim.world.put_down_cell` chooses, as the
  simulator does, and the object can be picked up there again. Put down multiplies the
  states (every object can lie next to every cell the robot stops at), so it is searched
  only when no plan without it exists: a plan that puts something down merely to carry
  another object a shorter way is not looked for, and in a world where one would exist
  (and a plan without put down exists too) the result is an upper bound of the optimum;
- `explore` is never needed.

The result is the number of ticks of the best plan, or None when no plan exists. The
agent's ticks divided by this number is its ratio to optimal.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from app.engine.model import Behaviour, holds_all, normalise
from app.sim.grid import Cell, bfs_distances, manhattan
from app.sim.perception import propositions, sensed_vocabulary
from app.sim.world import Action, ActionType, WorldConfig, put_down_cell

DEFAULT_MAX_STATES = 200_000


@dataclass(frozen=True, order=True)
class _Node:
    robot: Cell
    hand: str | None
    used: frozenset[str]
    internal: frozenset[str]
    placed: frozenset[tuple[str, Cell]] = frozenset()
    """Objects put down somewhere else than where they started, with their cells."""


@dataclass(frozen=True)
class Plan:
    """The best plan found: its length in ticks and the behaviours in order."""

    ticks: int
    steps: tuple[str, ...]


def optimal_plan(
    config: WorldConfig,
    cells: Mapping[str, Cell],
    behaviours: Sequence[Behaviour],
    internal: Iterable[str],
    goals: Iterable[str],
    *,
    max_states: int = DEFAULT_MAX_STATES,
    expand: Callable[[Iterable[str]], Iterable[str]] | None = None,
) -> Plan | None:
    """The shortest plan (in ticks) that makes every proposition of `goals` true.

    `cells` gives where each object stands; `internal` the true internal propositions at
    the start. Returns None when the goals cannot be reached (or more than `max_states`
    states would have to be searched). `expand` maps the sensed propositions of a state to
    what they also mean (an ontology's canonical and broader forms, `app.agent.ontology`).
    """
    internal, goals = list(internal), list(goals)
    for put_down in (False, True):
        search = _Search(config, cells, behaviours, put_down=put_down, expand=expand)
        plan = search.run(internal, goals, max_states)
        if plan is not None:
            return plan
    return None


class _Search:
    """Dijkstra over planner states; one instance per call of `optimal_plan`."""

    def __init__(
        self,
        config: WorldConfig,
        cells: Mapping[str, Cell],
        behaviours: Sequence[Behaviour],
        *,
        put_down: bool = True,
        expand: Callable[[Iterable[str]], Iterable[str]] | None = None,
    ) -> None:
        self.config = config
        self.cells = dict(cells)
        self.specs = {o.id: o for o in config.objects}
        self.names = {o.id: o.name for o in config.objects}
        self.expand = expand
        vocabulary = sensed_vocabulary(self.names.values())
        if expand is not None:
            vocabulary = [*vocabulary, *expand(vocabulary)]
        self.sensed = frozenset(normalise(p) for p in vocabulary)
        self.actions: list[tuple[Behaviour, Action]] = []
        for b in behaviours:
            try:
                action = Action.from_data(b.action)
            except ValueError:
                continue
            if action.type is ActionType.EXPLORE:
                continue
            if action.type is ActionType.PUT_DOWN and not put_down:
                continue
            self.actions.append((b, action))
        self._distances: dict[tuple[Cell, frozenset[Cell]], dict[Cell, int]] = {}
        self._resolved: dict[str, list[str]] = {}
        self._put_down: dict[tuple[Cell, frozenset[Cell]], Cell | None] = {}

    def run(self, internal: Iterable[str], goals: Iterable[str], max_states: int) -> Plan | None:
        wanted = frozenset(normalise(g) for g in goals)
        start = _Node(
            self.config.robot,
            None,
            frozenset(),
            frozenset(normalise(p) for p in internal) - self.sensed,
        )
        counter = itertools.count()
        frontier: list[tuple[int, int, _Node, tuple[str, ...]]] = [(0, next(counter), start, ())]
        best: dict[_Node, int] = {start: 0}
        while frontier:
            cost, _, node, steps = heapq.heappop(frontier)
            if best.get(node, cost) < cost:
                continue
            floor = self.floor(node)
            keys = self.keys(node, floor)
            if wanted <= keys:
                return Plan(cost, steps)
            if len(best) > max_states:
                return None
            for b, action in self.actions:
                if not holds_all(b, keys):
                    continue
                for nxt, step_cost in self.successors(node, b, action, floor):
                    total = cost + step_cost
                    if total < best.get(nxt, total + 1):
                        best[nxt] = total
                        heapq.heappush(frontier, (total, next(counter), nxt, (*steps, b.name)))
        return None

    def resolve(self, target: str | None) -> list[str]:
        """Object ids an action's target names (by id, else by name), memoised."""
        if target is None:
            return []
        found = self._resolved.get(target)
        if found is None:
            if target in self.specs:
                found = [target]
            else:
                found = [i for i, n in self.names.items() if normalise(n) == normalise(target)]
            self._resolved[target] = found
        return found

    def floor(self, node: _Node) -> dict[str, Cell]:
        """Objects still on the floor and where they are."""
        cells = {**self.cells, **dict(node.placed)} if node.placed else self.cells
        return {i: c for i, c in cells.items() if i not in node.used and i != node.hand}

    def keys(self, node: _Node, floor: Mapping[str, Cell]) -> frozenset[str]:
        """The true propositions (normalised) of a planner state."""
        reach = self.config.near_radius
        near = [self.names[i] for i, c in floor.items() if manhattan(c, node.robot) <= reach]
        sensed_now = propositions(
            found_names=[self.names[i] for i in floor],
            near_names=near,
            held_name=self.names[node.hand] if node.hand is not None else None,
            unexplored=False,
        )
        if self.expand is not None:
            sensed_now = list(self.expand(sensed_now))
        return node.internal | frozenset(normalise(p) for p in sensed_now)

    def distance_map(self, start: Cell, occupied: frozenset[Cell]) -> dict[Cell, int]:
        key = (start, occupied)
        if key not in self._distances:
            grid = self.config.grid
            self._distances[key] = bfs_distances(
                start, lambda c: not grid.is_wall(c) and c not in occupied
            )
        return self._distances[key]

    def successors(
        self, node: _Node, b: Behaviour, action: Action, floor: Mapping[str, Cell]
    ) -> list[tuple[_Node, int]]:
        """States reachable by running `b` once, with their cost in ticks."""
        kept = {p for p in node.internal if p not in b.delete_keys}
        internal = frozenset(kept | {p for p in b.add_keys if p not in self.sensed})
        reach = self.config.near_radius
        if action.type is ActionType.WAIT:
            return [(_Node(node.robot, node.hand, node.used, internal, node.placed), 1)]
        if action.type is ActionType.PUT_DOWN:
            return self.put_down(node, action, floor, internal)
        targets = [t for t in self.resolve(action.target) if t in floor]
        if action.type is ActionType.GO_TO:
            out: list[tuple[_Node, int]] = []
            dist = self.distance_map(node.robot, frozenset(floor.values()))
            for t in targets:
                if manhattan(floor[t], node.robot) <= reach:
                    continue
                for cell in self.config.grid.around(floor[t], reach):
                    d = dist.get(cell)
                    if d is not None and d > 0 and manhattan(cell, floor[t]) <= reach:
                        out.append((_Node(cell, node.hand, node.used, internal, node.placed), d))
            return out
        near = [t for t in targets if manhattan(floor[t], node.robot) <= reach]
        if action.type is ActionType.PICK_UP:
            if node.hand is not None or not near or not self.specs[near[0]].portable:
                return []
            return [(_Node(node.robot, near[0], node.used, internal, node.placed), 1)]
        # use: the held target (any held object when no target is named), or an adjacent one
        named = set(self.resolve(action.target)) if action.target is not None else None
        if node.hand is not None and (named is None or node.hand in named):
            used = node.used | {node.hand}
            return [(_Node(node.robot, None, used, internal, node.placed), 1)]
        if near:
            used = node.used | {near[0]}
            return [(_Node(node.robot, node.hand, used, internal, node.placed), 1)]
        return []

    def put_down(
        self, node: _Node, action: Action, floor: Mapping[str, Cell], internal: frozenset[str]
    ) -> list[tuple[_Node, int]]:
        """The held object (the named target only) onto the simulator's put-down cell."""
        if node.hand is None:
            return []
        if action.target is not None and node.hand not in self.resolve(action.target):
            return []
        occupied = frozenset(floor.values())
        key = (node.robot, occupied)
        if key not in self._put_down:
            self._put_down[key] = put_down_cell(self.config.grid, node.robot, occupied)
        cell = self._put_down[key]
        if cell is None:
            return []
        placed = frozenset({(i, c) for i, c in node.placed if i != node.hand} | {(node.hand, cell)})
        return [(_Node(node.robot, None, node.used, internal, placed), 1)]
