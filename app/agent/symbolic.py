"""A symbolic model of the robot's *known* behaviours, for progress, look-ahead and planning.

The robot never sees the true map here: a state is the set of true propositions
(normalised keys), and a step is a known behaviour applied STRIPS-fashion to the
propositions its senses do not decide, S' = (S − del) ∪ add. The sensed propositions
(`app.sim.perception`) change as the robot's own actions change them, which it knows
about itself:

- `go_to T` needs `T Found` and not `Near T`; afterwards `Near T` is true and every other
  `Near X` false (the robot has walked away);
- `pick_up T` needs `Near T` and `Hand Empty`; afterwards `Have T`, `Hand Full` true,
  `Near T`, `T Found`, `Hand Empty` false;
- `use T` needs `Have T` (then `Have T`, `Hand Full` false, `Hand Empty` true) or
  `Near T` (then `Near T`, `T Found` false); `T` is used up either way;
- `put_down` (the held object H) makes `Have H`, `Hand Full` false and `Hand Empty`,
  `H Found`, `Near H` true;
- `explore` behaviours are not steps; instead, while `Unexplored` is true, a pseudo-step
  **find T** makes `T Found` true for an object T that a known behaviour names (an action
  target or a `T Found` precondition) and that was never seen, held or used up: what
  exploring is for. Its cost is `FIND_COST`.

Costs are ticks: a `go_to` costs its estimated walk (breadth-first over the robot's
memory map between the cells where it remembers the objects, Manhattan distance when no
path is known, `UNKNOWN_DISTANCE` when a cell is not known), every other step 1.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from app.engine.model import Behaviour, normalise
from app.sim.perception import (
    HAND_EMPTY,
    HAND_FULL,
    UNEXPLORED,
    found,
    have,
    near,
    sensed_vocabulary,
)

FIND_COST = 10
"""Estimated ticks of exploring to find an object never seen (a find pseudo-step)."""
UNKNOWN_DISTANCE = 10
"""Estimated ticks of a walk whose end cells are not both known."""
DEFAULT_NODE_BUDGET = 4000
"""Search nodes expanded at most per plan (the bounded cost per tick)."""
FIND = "find "
"""Prefix of a find pseudo-step's name in a plan (`find Sugar`)."""
LEARN = "learn "
"""Prefix of a learn pseudo-step (`SymbolicModel(imagine=...)`)."""
IMAGINED = "imagined "
"""Prefix of an imagined step: a walk to or a pick-up of an object whose tag was not read,
which its own tag usually teaches (`SymbolicModel(imagine=...)`)."""
_USED = "\x00used "
_HAND_EMPTY, _HAND_FULL, _UNEXPLORED = (normalise(p) for p in (HAND_EMPTY, HAND_FULL, UNEXPLORED))

Keys = frozenset[str]


@dataclass(frozen=True)
class Step:
    """One step the model can take: a known behaviour, or finding an object by exploring."""

    name: str
    pre: Keys
    """The plain preconditions (all must hold)."""
    add: Keys
    delete: Keys
    kind: str
    """`go_to`, `pick_up`, `use`, `put_down`, `wait` or `find`."""
    target: str | None = None
    """The target object's name, normalised."""
    options: tuple[Keys, ...] = ()
    """The OR entries (`model.AnyOf`): one key of each must hold."""

    def runs_in(self, state: Keys) -> bool:
        """Whether every precondition entry holds in `state`."""
        return self.pre <= state and all(not o.isdisjoint(state) for o in self.options)


@dataclass(frozen=True)
class SymbolicPlan:
    """A plan over known behaviours: steps in order and their estimated cost in ticks."""

    steps: tuple[str, ...]
    cost: float
    expanded: int


class SymbolicModel:
    """The known behaviours as steps over proposition sets (module docstring)."""

    def __init__(
        self,
        behaviours: Iterable[Behaviour],
        objects: Mapping[str, str],
        *,
        cells: Mapping[str, tuple[int, int]] | None = None,
        never_findable: Iterable[str] = (),
        robot: tuple[int, int] | None = None,
        walk: Callable[[tuple[int, int], tuple[int, int]], int | None] | None = None,
        imagine: Iterable[str] | None = None,
    ) -> None:
        """`objects`: object id → name, the names the robot's senses know (its sensed
        vocabulary; an action may name its target by either);
        `cells`: object name → the cell where the robot remembers it; `never_findable`:
        names seen already (so exploring will not find them again); `robot`: the robot's
        cell now (where the first walk starts); `walk(a, b)`: the moves from cell a to a
        cell next to b on the robot's memory map (None: no known path; Manhattan
        distance when not given); `imagine`: the objects whose tag the robot has not read
        (never seen, or the read failed): add a walk to and a pick-up of each that a known
        behaviour names, where no known behaviour does them (its own tag usually teaches
        them; the robot cannot know yet whether it can), and, while
        `Unexplored`, a pseudo-step **learn p** for every proposition p that a known
        behaviour needs, no known behaviour adds and the senses do not decide: a tag not
        read yet may teach how to make it true (`settle` takes out those the robot has
        seen true: one a tag stated, that a known step deletes and none restores). A learn
        step needs the hand empty: the way a tag teaches is unknown, and in these worlds
        it mostly carries something (water in a jug), so holding a thing whose use waits
        for p, with no known way to put it down, is a dead end (an onion picked up before
        the soup has water: measured 8 of 20 seeds cooked without this, 20 of 20 with it,
        `tests/worlds/soup-chain.json`). With
        `imagine`, a thing the robot has never sensed but a known behaviour needs in the
        hand (`Have Stamp`, or a `use` of `Stamp`) is an imagined object: it may be found
        while unexplored and takes the one hand like any other (learning `Have Stamp`
        outright would hide that holding the parcel first leaves no hand for it)."""
        self.robot = robot
        self.walk = walk
        behaviours = list(behaviours)
        names = list(dict.fromkeys(objects.values()))
        imaginary = _imaginary(behaviours, objects) if imagine is not None else []
        names += imaginary
        self.ids = {normalise(i): normalise(n) for i, n in objects.items()}
        self.display = {normalise(n): n for n in names}
        self.sensed = frozenset(normalise(p) for p in sensed_vocabulary(names))
        self.cells = {normalise(k): v for k, v in (cells or {}).items()}
        self.steps: list[Step] = []
        wanted: set[str] = set()
        for b in behaviours:
            step = self._step(b)
            if step is None:
                continue
            self.steps.append(step)
            if step.target is not None:
                wanted.add(step.target)
            for key in b.pre_keys:
                for name in self.display:
                    if key == normalise(found(self.display[name])):
                        wanted.add(name)
        seen = {normalise(n) for n in never_findable}
        self.wanted = sorted(n for n in wanted if n in self.display)
        """Objects that known behaviours name."""
        self.findable = [n for n in self.wanted if n not in seen]
        self.learnable: list[str] = []
        if imagine is not None:
            untagged = {normalise(n) for n in [*imagine, *imaginary]}
            needed = {k for st in self.steps for k in st.pre.union(*st.options)}
            made = {k for st in self.steps for k in self._adds(st)}
            self.learnable = sorted(needed - made - self.sensed)
            done = {(step.kind, step.target) for step in self.steps}
            for name in self.wanted:
                if name not in untagged:
                    continue
                shown = self.display[name]
                for kind, verb in (("go_to", "Go to"), ("pick_up", "Pick up")):
                    if (kind, name) not in done:
                        self.steps.append(
                            Step(
                                f"{IMAGINED}{verb} {shown}",
                                frozenset(),
                                frozenset(),
                                frozenset(),
                                kind,
                                name,
                            )
                        )
        self.open_propositions = tuple(self.learnable)

    def _step(self, b: Behaviour) -> Step | None:
        data = b.action or {}
        kind = str(data.get("type", "wait"))
        if kind == "explore":
            return None
        raw = data.get("target")
        target = normalise(raw) if isinstance(raw, str) and raw else None
        if target is not None and target not in self.display:
            target = self.ids.get(target)
        pre = {k for entry in b.pre_entries if len(entry) == 1 for k in entry}
        options = tuple(entry for entry in b.pre_entries if len(entry) > 1)
        add = {k for k in b.add_keys if k not in self.sensed}
        delete = {k for k in b.delete_keys if k not in self.sensed}
        if kind not in ("go_to", "pick_up", "use", "put_down", "wait"):
            return None
        if kind in ("go_to", "pick_up") and target is None:
            return None
        if kind == "use" and raw and target is None:
            kind = "wait"  # an object the senses do not know: not the one in the hand
        return Step(
            b.name, frozenset(pre), frozenset(add), frozenset(delete), kind, target, options
        )

    # --- transitions -------------------------------------------------------------------

    def _held(self, state: Keys) -> str | None:
        for name, shown in self.display.items():
            if normalise(have(shown)) in state:
                return name
        return None

    def successors(self, state: Keys) -> list[tuple[str, Keys, float]]:
        """(step name, next state, cost in ticks) for every step that can run in `state`."""
        out: list[tuple[str, Keys, float]] = []
        for step in self.steps:
            nxt = self.apply(step, state)
            if nxt is not None:
                out.append((step.name, nxt, self.cost(step, state)))
        if _UNEXPLORED in state:
            for name in self.findable:
                shown = self.display[name]
                if (
                    normalise(found(shown)) in state
                    or normalise(have(shown)) in state
                    or _USED + name in state
                ):
                    continue
                out.append(
                    (
                        FIND + shown,
                        state | {normalise(found(shown)), "\x00found " + name},
                        FIND_COST,
                    )
                )
            if _HAND_EMPTY in state:
                out.extend(
                    (LEARN + p, state | {p}, FIND_COST) for p in self.learnable if p not in state
                )
        return out

    def apply(self, step: Step, state: Keys) -> Keys | None:
        """The state after `step`, or None when it cannot run (or would change nothing)."""
        if not step.runs_in(state):
            return None
        s = set(state)
        s -= step.delete
        s |= step.add
        t = step.target
        shown = self.display.get(t) if t is not None else None
        if step.kind == "go_to":
            assert shown is not None
            if normalise(found(shown)) not in state or normalise(near(shown)) in state:
                return None
            s = {k for k in s if not self._is_near(k)}
            s.add(normalise(near(shown)))
        elif step.kind == "pick_up":
            assert shown is not None
            if normalise(near(shown)) not in state or _HAND_EMPTY not in state:
                return None
            s -= {normalise(near(shown)), normalise(found(shown)), _HAND_EMPTY}
            s |= {normalise(have(shown)), _HAND_FULL}
        elif step.kind == "use":
            held = self._held(state)
            if shown is None or held == t:
                if held is None:
                    return None
                held_shown = self.display[held]
                s -= {normalise(have(held_shown)), _HAND_FULL}
                s |= {_HAND_EMPTY, _USED + held}
            elif normalise(near(shown)) in state:
                s -= {normalise(near(shown)), normalise(found(shown))}
                s.add(_USED + str(t))
            else:
                return None
        elif step.kind == "put_down":
            held = self._held(state)
            if held is None:
                return None
            held_shown = self.display[held]
            s -= {normalise(have(held_shown)), _HAND_FULL}
            s |= {_HAND_EMPTY, normalise(found(held_shown)), normalise(near(held_shown))}
        result = frozenset(s)
        return result if result != state else None

    def replay(self, state: Keys, steps: Sequence[str]) -> list[Keys]:
        """The states after each step of a plan, from `state` (markers removed)."""
        out: list[Keys] = []
        for name in steps:
            nxt = next((n for step, n, _c in self.successors(state) if step == name), None)
            if nxt is None:
                break
            out.append(visible(nxt))
            state = nxt
        return out

    def _is_near(self, key: str) -> bool:
        return key.startswith("near ") and key in self.sensed

    def position(self, state: Keys) -> str | None:
        """The object the robot stands next to in `state` (None: where it is now)."""
        for name, shown in self.display.items():
            if normalise(near(shown)) in state:
                return name
        return None

    def cost(self, step: Step, state: Keys) -> float:
        if step.kind != "go_to":
            return 1.0
        assert step.target is not None
        end = self.cells.get(step.target)
        here = self.position(state)
        start = self.cells.get(here) if here is not None else self.robot
        if end is None or start is None or "\x00found " + step.target in state:
            return float(UNKNOWN_DISTANCE)
        if self.walk is not None:
            moves = self.walk(start, end)
            if moves is not None:
                return float(max(1, moves - (1 if here is not None else 0)))
        return float(max(1, abs(end[0] - start[0]) + abs(end[1] - start[1]) - 1))

    # --- distance and search -----------------------------------------------------------

    def relaxed_distance(
        self, state: Keys, goal: str, *, optimistic: bool = True, additive: bool = True
    ) -> float:
        """h_add(G): the additive delete-relaxation estimate of the number of steps still
        needed for `goal` (each step counted 1): c(p) = 0 for p true, else the least
        1 + Σ c(q), q ∈ pre(step), over the steps adding p; c(G) = c(goal key). An OR
        entry of a step costs its cheapest alternative, min c(q) over q in the entry.

        `optimistic` (the progress estimate): an object that a known behaviour names can
        be found (while `Unexplored`), walked to and picked up, one step each, even
        before the behaviours doing so are known (they usually come on its own tag).
        Without it only known steps count and nothing is found: a finite value then means
        the goal is reachable with what the robot knows. Infinity when nothing reaches it.
        `additive` False gives h_max instead (max instead of Σ: a lower bound on the steps,
        which the planner's A* needs).
        """
        key = normalise(goal)
        cost: dict[str, float] = {p: 0.0 for p in state}
        if key in cost:
            return 0.0
        steps = [(s.pre | self._implicit(s), s.options, self._adds(s)) for s in self.steps]
        if optimistic:
            if _UNEXPLORED in state:
                steps.extend((frozenset(), (), frozenset({p})) for p in self.learnable)
            findable = set(self.findable)
            for name in self.wanted:
                shown = self.display[name]
                if _USED + name in state:
                    continue
                f, n = normalise(found(shown)), normalise(near(shown))
                if (
                    name in findable
                    and _UNEXPLORED in state
                    and normalise(have(shown)) not in state
                ):
                    steps.append((frozenset(), (), frozenset({f})))
                steps.append((frozenset({f}), (), frozenset({n})))
                steps.append((frozenset({n, _HAND_EMPTY}), (), frozenset({normalise(have(shown))})))
        changed = True
        while changed:
            changed = False
            for pre, options, adds in steps:
                total = _entry_cost(cost, pre, options, additive)
                if total is None:
                    continue
                total += 1.0
                for p in adds:
                    if total < cost.get(p, float("inf")):
                        cost[p] = total
                        changed = True
        return cost.get(key, float("inf"))

    def _implicit(self, step: Step) -> Keys:
        shown = self.display.get(step.target) if step.target is not None else None
        if shown is None:
            return frozenset()
        if step.kind == "go_to":
            return frozenset({normalise(found(shown))})
        if step.kind == "pick_up":
            return frozenset({normalise(near(shown)), _HAND_EMPTY})
        return frozenset()

    def _adds(self, step: Step) -> Keys:
        shown = self.display.get(step.target) if step.target is not None else None
        extra: set[str] = set()
        if shown is not None and step.kind == "go_to":
            extra.add(normalise(near(shown)))
        elif shown is not None and step.kind == "pick_up":
            extra |= {normalise(have(shown)), _HAND_FULL}
        elif step.kind in ("use", "put_down"):
            extra.add(_HAND_EMPTY)
        return step.add | frozenset(extra)

    def plan(
        self, state: Keys, goals: Sequence[str], *, budget: int = DEFAULT_NODE_BUDGET
    ) -> SymbolicPlan | None:
        """The cheapest plan (in estimated ticks) making every goal true: A* with
        h = the largest h_max of the goals (steps cost at least one tick, so h is a lower
        bound and the plan is the cheapest under the cost estimates), at most `budget`
        expansions. None when no plan exists or the budget runs out."""
        wanted = [normalise(g) for g in goals]
        start = frozenset(state)
        counter = itertools.count()

        def h(s: Keys) -> float:
            return max((self.relaxed_distance(s, g, additive=False) for g in wanted), default=0.0)

        h0 = h(start)
        if h0 == float("inf"):
            return None
        frontier: list[tuple[float, int, float, Keys, tuple[str, ...]]] = [
            (h0, next(counter), 0.0, start, ())
        ]
        best: dict[Keys, float] = {start: 0.0}
        expanded = 0
        walks = {step.name for step in self.steps if step.kind == "go_to"}
        while frontier and expanded < budget:
            _f, _n, g, s, steps = heapq.heappop(frontier)
            if best.get(s, g) < g:
                continue
            if all(w in s for w in wanted):
                return SymbolicPlan(steps, g, expanded)
            expanded += 1
            walked = bool(steps) and steps[-1] in walks
            for name, nxt, c in self.successors(s):
                if walked and name in walks:
                    continue  # two walks in a row: the first was for nothing
                total = g + c
                if total >= best.get(nxt, float("inf")):
                    continue
                hn = h(nxt)
                if hn == float("inf"):
                    continue
                best[nxt] = total
                heapq.heappush(frontier, (total + hn, next(counter), total, nxt, (*steps, name)))
        return None

    def reachable(
        self, state: Keys, goals: Sequence[str], *, budget: int = DEFAULT_NODE_BUDGET
    ) -> bool | None:
        """Whether some sequence of steps makes every goal true from `state`: greedy
        best-first search on Σ h_add (optimistic, so a state it calls unreachable is one;
        such states are pruned). True: a sequence was found; False: none exists (the
        reachable states are exhausted); None: the budget of expansions ran out first."""
        wanted = [normalise(g) for g in goals]
        start = frozenset(state)
        if all(w in start for w in wanted):
            return True

        def h(s: Keys) -> float:
            return sum(self.relaxed_distance(s, g) for g in wanted)

        h0 = h(start)
        if h0 == float("inf"):
            return False
        counter = itertools.count()
        frontier: list[tuple[float, int, Keys]] = [(h0, next(counter), start)]
        seen = {start}
        expanded = 0
        while frontier:
            if expanded >= budget:
                return None
            _h, _n, s = heapq.heappop(frontier)
            expanded += 1
            for _name, nxt, _c in self.successors(s):
                if nxt in seen:
                    continue
                seen.add(nxt)
                if all(w in nxt for w in wanted):
                    return True
                hn = h(nxt)
                if hn < float("inf"):
                    heapq.heappush(frontier, (hn, next(counter), nxt))
        return False

    def settle(self, true: Keys) -> None:
        """Learnable propositions: the open ones not in `true` (what the robot sees now)."""
        self.learnable = [p for p in self.open_propositions if p not in true]

    def approach(self, step: Step, state: Keys) -> Keys | None:
        """The state from which `step` runs: `state` itself, or, when all `step` lacks is
        being next to one found object T, the state after walking to T (every other
        `Near` false); None otherwise."""
        if step.runs_in(state):
            return state
        unmet = step.pre - state
        if len(unmet) != 1 or not all(not o.isdisjoint(state) for o in step.options):
            return None
        (key,) = unmet
        target = next(
            (n for n, shown in self.display.items() if normalise(near(shown)) == key), None
        )
        if target is None or normalise(found(self.display[target])) not in state:
            return None
        return frozenset({k for k in state if not self._is_near(k)} | {key})

    def step(self, name: str) -> Step | None:
        """The step of the known behaviour `name` (None: not modelled)."""
        return next((s for s in self.steps if s.name == name), None)


def _imaginary(behaviours: Sequence[Behaviour], objects: Mapping[str, str]) -> list[str]:
    """Things the behaviours need in the hand (`Have X`) or use by name that are no sensed
    object: imagined objects of `SymbolicModel(imagine=...)`, normalised names."""
    known = {normalise(n) for n in objects.values()} | {normalise(i) for i in objects}
    out: dict[str, None] = {}
    for b in behaviours:
        for key in b.pre_keys:
            if key.startswith("have ") and key[5:] not in known:
                out[key[5:]] = None
        data = b.action or {}
        raw = data.get("target")
        if data.get("type") == "use" and isinstance(raw, str) and raw:
            if normalise(raw) not in known:
                out[normalise(raw)] = None
    return list(out)


def _entry_cost(
    cost: dict[str, float], pre: Keys, options: tuple[Keys, ...], additive: bool
) -> float | None:
    """Σ (or max) of c(q) over the plain preconditions and, per OR entry, its cheapest
    alternative; None while one of them has no cost yet."""
    total = 0.0
    for p in pre:
        c = cost.get(p)
        if c is None:
            return None
        total = total + c if additive else max(total, c)
    for option in options:
        known = [cost[q] for q in option if q in cost]
        if not known:
            return None
        total = total + min(known) if additive else max(total, min(known))
    return total


def visible(state: Keys) -> Keys:
    """A search state without the planner's own markers (used up, found by exploring)."""
    return frozenset(k for k in state if not k.startswith("\x00"))
