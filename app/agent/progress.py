"""Goal progress, failed goals and their retry (table 3-1 "goal cannot be achieved").

**Distance.** A goal's distance d(G) is the additive delete-relaxation estimate of the
steps of *known* behaviours still needed from the current state
(`SymbolicModel.relaxed_distance`, h_add with unit costs, exploring to find an object
counted as one step); ∞ when no chain of known behaviours reaches it.

**Progress.** A goal taking part *progresses* at tick t when
1. d_t(G) is lower than every distance it had since it last progressed (a new record,
   so walking back and forth between two objects, d = 5, 4, 5, 4, …, progresses once), or
2. something new was learned that serves it: a behaviour serving G became known, or an
   object named in the propositions of G's behaviours was found (the record restarts
   from the current d), or
3. G is served by an exploring behaviour and the number of unknown map cells reached a
   new minimum (the `Explore` goal's progress is the map).

**Failure.** A goal that takes part, has not progressed for F ticks and was *tried* in
at least F/2 of them (a behaviour serving it was selected: effort without progress; a
tick whose behaviour serves k goals taking part counts 1/k for each, so walking to the box
that three goals need is no one goal's failure) becomes `failed`, with a reason; a goal
that only waits for its turn never fails (two goals tried by turns in long walks, as in
the alternation Go to Charger ↔ Go to Postbox, each get about half the ticks). A tick in
which the robot selects nothing at all is no goal's turn: it counts 1 for every goal
taking part that did not progress, so a goal no known behaviour can reach (d = ∞, say
its tool is nowhere in the explored world) fails after F idle ticks instead of holding an
idle robot for ever. A
behaviour whose action fails `ACTION_RETRIES` times in a row is **suspended**: it leaves
the network for W · 2^(j−1) ticks after its j-th suspension, so another known behaviour
that makes what it makes gets its turn (a jammed lock, and a crowbar); where there is no
such alternative it also fails the goals it serves. A failed goal leaves the
network with the behaviours serving only it (as a cancelled goal does), so the others
proceed. It is **retried** (active again) as soon as something new is learned that serves
it (rule 2), or after a back-off of F · 2^(k−1) ticks after its k-th failure.

**F** is the run's stuck window W (`stuck_window`): twice the longest shortest path of
the map's floor (the double-sweep estimate), at least `MIN_WINDOW`. A working robot
progresses at least once per walk to an object (arriving makes `Near X` true, using it
lowers d), and one walk is at most that longest path: two walks without progress mean
the robot is not getting anywhere.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from app.sim.grid import GridMap, bfs_distances

ACTION_RETRIES = 3
"""Consecutive failures of one behaviour's action before they count against its goals."""
MIN_WINDOW = 20
INF = float("inf")


def longest_path_estimate(grid: GridMap, start: tuple[int, int]) -> int:
    """The double-sweep estimate of the floor's longest shortest path: the farthest
    distance from the cell farthest from `start` (exact on trees, a lower bound in general)."""

    def passable(cell: tuple[int, int]) -> bool:
        return grid.in_bounds(cell) and not grid.is_wall(cell)

    first = bfs_distances(start, passable)
    if not first:
        return 0
    far = max(first, key=lambda c: (first[c], c))
    return max(bfs_distances(far, passable).values(), default=0)


def stuck_window(grid: GridMap, start: tuple[int, int]) -> int:
    """W = max(MIN_WINDOW, 2 · longest shortest path) (module docstring)."""
    return max(MIN_WINDOW, 2 * longest_path_estimate(grid, start))


@dataclass
class GoalProgress:
    """What the tracker remembers of one goal."""

    best: float = INF
    last: int = 0
    """The tick it last progressed (or started taking part)."""
    effort: float = 0.0
    """Ticks since `last` in which a behaviour serving it was selected, each shared
    equally among the goals taking part that the behaviour serves, plus the idle ones."""
    idle: int = 0
    """Ticks since `last` in which the robot selected nothing."""
    knowledge: tuple[int, int] = (0, 0)
    unknown: int | None = None
    failures: int = 0
    retry_at: int | None = None
    reachable_tick: int | None = None
    """The first tick its distance was finite without exploring (all it needs known)."""

    def to_data(self) -> dict[str, Any]:
        return {
            "best": None if self.best == INF else self.best,
            "last": self.last,
            "effort": self.effort,
            "idle": self.idle,
            "knowledge": list(self.knowledge),
            "unknown": self.unknown,
            "failures": self.failures,
            "retry_at": self.retry_at,
            "reachable_tick": self.reachable_tick,
        }

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> GoalProgress:
        best = data["best"]
        know = data["knowledge"]
        return cls(
            best=INF if best is None else float(best),
            last=int(data["last"]),
            effort=float(data["effort"]),
            idle=int(data.get("idle", 0)),
            knowledge=(int(know[0]), int(know[1])),
            unknown=None if data["unknown"] is None else int(data["unknown"]),
            failures=int(data["failures"]),
            retry_at=None if data["retry_at"] is None else int(data["retry_at"]),
            reachable_tick=(
                None if data["reachable_tick"] is None else int(data["reachable_tick"])
            ),
        )


@dataclass(frozen=True)
class GoalView:
    """A goal as the tracker needs it each tick."""

    name: str
    condition: str
    status: str
    """`active`, `failed`, … (`GoalStatus` values)."""
    takes_part: bool
    distance: float
    reachable: bool
    """Whether its distance is finite without exploring."""
    serving: frozenset[str]
    """The known behaviours that serve it."""
    found: int
    """How many objects named in its behaviours' propositions the robot has found."""
    explores: bool
    """Whether an exploring behaviour serves it."""


@dataclass(frozen=True)
class Verdict:
    """The tracker's findings for one tick."""

    progressed: tuple[str, ...] = ()
    fail: tuple[tuple[str, str], ...] = ()
    """(goal, reason) for goals to mark failed."""
    retry: tuple[tuple[str, str], ...] = ()
    """(goal, why) for failed goals to make active again."""
    suspend: tuple[str, ...] = ()
    """Behaviours suspended this tick (their action failed `ACTION_RETRIES` times)."""


class ProgressTracker:
    """Per-goal progress, failure and retry (module docstring); plain data, snapshotted."""

    def __init__(self, window: int, *, failure_window: int | None = None) -> None:
        self.window = window
        self.failure_window = window if failure_window is None else failure_window
        """F; 0 switches failing off."""
        self.goals: dict[str, GoalProgress] = {}
        self.streak: tuple[str | None, int] = (None, 0)
        """(behaviour, consecutive failed actions)."""
        self.suspended: dict[str, int] = {}
        """Behaviour → the tick from which it may run again."""
        self.suspensions: dict[str, int] = {}
        """Behaviour → how often it was suspended."""

    def suspended_at(self, tick: int) -> dict[str, int]:
        """The behaviours suspended at `tick`, with the tick each may run again."""
        return {b: until for b, until in self.suspended.items() if tick < until}

    def update(
        self,
        tick: int,
        goals: Iterable[GoalView],
        *,
        selected: str | None,
        action_failed: bool,
        message: str,
        unknown: int,
        alternative: Callable[[str], bool] | None = None,
    ) -> Verdict:
        """Judge one tick (after the action): who progressed, who fails, who is retried,
        which behaviour is suspended; `alternative(b)`: whether another known behaviour
        makes what b makes (then b's goals do not fail with it)."""
        progressed: list[str] = []
        fail: list[tuple[str, str]] = []
        retry: list[tuple[str, str]] = []
        views = list(goals)
        failed_action = self._streak(selected, action_failed)
        suspend: tuple[str, ...] = ()
        if failed_action is not None:
            j = self.suspensions.get(failed_action, 0) + 1
            self.suspensions[failed_action] = j
            self.suspended[failed_action] = tick + 1 + self.window * 2 ** (j - 1)
            suspend = (failed_action,)
            if alternative is not None and alternative(failed_action):
                failed_action = None  # suspended only: the alternative gets its turn
        sharing = sum(1 for v in views if v.takes_part and selected in v.serving)
        for view in views:
            p = self.goals.setdefault(view.name, GoalProgress(last=tick, unknown=unknown))
            knowledge = (len(view.serving), view.found)
            learned = knowledge != p.knowledge and (
                knowledge[0] > p.knowledge[0] or knowledge[1] > p.knowledge[1]
            )
            p.knowledge = knowledge
            if view.reachable and p.reachable_tick is None:
                p.reachable_tick = tick
            if view.status == "failed":
                if learned:
                    retry.append((view.name, "learned something that serves it"))
                elif p.retry_at is not None and tick >= p.retry_at:
                    retry.append((view.name, f"back-off of {p.retry_at - p.last} ticks over"))
                continue
            if not view.takes_part:
                p.last, p.effort, p.idle, p.best = tick, 0.0, 0, view.distance
                p.unknown = unknown
                continue
            moved = learned or view.distance < p.best
            if view.explores and (p.unknown is None or unknown < p.unknown):
                moved = True
                p.unknown = unknown
            if learned:
                p.best = view.distance
            elif view.distance < p.best:
                p.best = view.distance
            if moved:
                progressed.append(view.name)
                p.last, p.effort, p.idle = tick, 0.0, 0
            elif selected is None:
                p.effort += 1.0
                p.idle += 1
            elif selected in view.serving:
                p.effort += 1 / sharing
            if failed_action is not None and failed_action in view.serving:
                fail.append(
                    (
                        view.name,
                        f"{failed_action} failed {ACTION_RETRIES} times in a row: {message}",
                    )
                )
            elif (
                self.failure_window > 0
                and tick - p.last >= self.failure_window
                and 2 * p.effort >= self.failure_window
            ):
                d = "no chain of known behaviours" if view.distance == INF else f"{view.distance:g}"
                idled = f", the robot idle in {p.idle} of them" if p.idle else ""
                fail.append(
                    (view.name, f"no progress for {tick - p.last} ticks (distance {d}{idled})")
                )
        for name, _reason in fail:
            p = self.goals[name]
            p.failures += 1
            p.last = tick
            p.retry_at = tick + self.failure_window * 2 ** (p.failures - 1)
        distances = {v.name: v.distance for v in views}
        for name, _why in retry:
            p = self.goals[name]
            # the record restarts from where the goal is now: being retried is no progress
            p.last, p.effort, p.idle, p.best, p.retry_at = tick, 0.0, 0, distances[name], None
        for b in [b for b, until in self.suspended.items() if tick + 1 >= until]:
            del self.suspended[b]
        return Verdict(tuple(progressed), tuple(fail), tuple(retry), suspend)

    def _streak(self, selected: str | None, failed: bool) -> str | None:
        """The behaviour whose action has just failed ACTION_RETRIES times in a row."""
        name, count = self.streak
        if not failed or selected is None:
            self.streak = (None, 0)
            return None
        count = count + 1 if name == selected else 1
        if count >= ACTION_RETRIES:
            self.streak = (None, 0)
            return selected
        self.streak = (selected, count)
        return None

    def to_data(self) -> dict[str, Any]:
        return {
            "window": self.window,
            "failure_window": self.failure_window,
            "goals": {n: g.to_data() for n, g in self.goals.items()},
            "streak": [self.streak[0], self.streak[1]],
            "suspended": dict(self.suspended),
            "suspensions": dict(self.suspensions),
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        self.goals = {n: GoalProgress.from_data(g) for n, g in dict(data["goals"]).items()}
        streak = data["streak"]
        self.streak = (streak[0], int(streak[1]))
        self.suspended = {str(k): int(v) for k, v in dict(data.get("suspended", {})).items()}
        self.suspensions = {str(k): int(v) for k, v in dict(data.get("suspensions", {})).items()}
