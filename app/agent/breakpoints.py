"""Breakpoints: conditions on a run's ticks that pause it (issue 9 item 4).

A breakpoint is checked after every tick, on what the tick reports (`TickResult`); when
its condition holds it *fires*: the tick's record lists a `Hit` saying which breakpoint,
the tick and why, and the web runner pauses. The kinds, with when each fires:

- ``goal_discovered``, ``goal_waiting``, ``goal_completed``, ``goal_failed`` (optional
  ``goal``: only that goal): a goal change of the tick is ``discovered``, ``discovered``
  with status ``new`` (it waits for a person's approval), ``completed``, ``failed``;
- ``selection_changed``: the selected behaviour differs from the previous tick's (not on
  a run's first checked tick: there is nothing to compare with);
- ``behaviour_selected`` (``behaviour``): that behaviour becomes the selected one (it was
  not selected in the previous tick, so a walk of 30 ticks stops once, not 30 times);
- ``energy_crosses`` (``behaviour``, ``value``, ``direction`` ``up``, ``down`` or
  ``either``): e(t−1) < v ≤ e(t) is crossing upward, e(t−1) ≥ v > e(t) downward; a
  behaviour without energy in either tick (not in the network) crosses nothing;
- ``stuck`` (optional ``window`` W, default the agent's `stuck_window`): no goal
  progressed for W ticks in a row; fires once per such stretch, at its W-th tick;
- ``oscillation`` (optional ``window``): as ``stuck``, when the stretch's selection keeps
  switching (`app.experiments.stuck.detect_stuck` gives the stretch the kind
  ``oscillation``: at least two behaviours and a switch in at least half the pairs).

Behaviour and goal names are not checked against what the robot knows: both are learned
during the run, so a breakpoint may name one that is not known yet.

`BreakpointWatch` keeps the breakpoints and the little they need from earlier ticks (the
previous selection and energies, the current stretch without progress), all of it in
`to_data`, so a snapshot of the agent keeps them and a replay fires the same hits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, field_validator

from app.experiments.stuck import detect_stuck

MAX_BREAKPOINTS = 100
"""Most breakpoints one run holds."""
MAX_WINDOW = 10_000
"""Longest ``window`` of a stuck or oscillation breakpoint (the stretch kept is this long)."""
MAX_NAME = 200

Name = Annotated[str, Field(min_length=1, max_length=MAX_NAME)]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class GoalBreakpoint(_Spec):
    """Fires on a goal change of the tick (module docstring)."""

    kind: Literal["goal_discovered", "goal_waiting", "goal_completed", "goal_failed"]
    goal: Name | None = Field(None, description="only this goal (any goal when absent)")


class SelectionChanged(_Spec):
    """Fires when the selected behaviour differs from the previous tick's."""

    kind: Literal["selection_changed"]


class BehaviourSelected(_Spec):
    """Fires when `behaviour` becomes the selected behaviour."""

    kind: Literal["behaviour_selected"]
    behaviour: Name


class EnergyCrosses(_Spec):
    """Fires when `behaviour`'s energy crosses `value` in `direction`."""

    kind: Literal["energy_crosses"]
    behaviour: Name
    value: float
    direction: Literal["up", "down", "either"] = "either"

    @field_validator("value")
    @classmethod
    def _finite(cls, value: float) -> float:
        if not math.isfinite(value):
            raise ValueError("value must be a finite number")
        return value


class NoProgress(_Spec):
    """Fires when no goal progressed for `window` ticks (``oscillation``: and the
    selection kept switching)."""

    kind: Literal["stuck", "oscillation"]
    window: int | None = Field(
        None, ge=2, le=MAX_WINDOW, description="ticks without progress (default: stuck_window)"
    )


BreakpointSpec = Annotated[
    GoalBreakpoint | SelectionChanged | BehaviourSelected | EnergyCrosses | NoProgress,
    Field(discriminator="kind"),
]
"""One breakpoint's condition, told apart by ``kind``."""

SPEC_ADAPTER: TypeAdapter[BreakpointSpec] = TypeAdapter(BreakpointSpec)

KINDS = (
    "goal_discovered",
    "goal_waiting",
    "goal_completed",
    "goal_failed",
    "selection_changed",
    "behaviour_selected",
    "energy_crosses",
    "stuck",
    "oscillation",
)

_GOAL_CHANGE = {
    "goal_discovered": "discovered",
    "goal_waiting": "discovered",
    "goal_completed": "completed",
    "goal_failed": "failed",
}


@dataclass(frozen=True)
class Breakpoint:
    """A breakpoint of the run: its id (1, 2, … in the order added), its condition and how
    often it fired."""

    id: int
    spec: BreakpointSpec
    hits: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {"id": self.id, **self.spec.model_dump(), "hits": self.hits}


@dataclass(frozen=True)
class Hit:
    """A breakpoint that fired: which, at which tick, and why (a sentence)."""

    id: int
    kind: str
    tick: int
    reason: str

    def as_dict(self) -> dict[str, Any]:
        return {"id": self.id, "kind": self.kind, "tick": self.tick, "reason": self.reason}


def _energy(value: float) -> str:
    """An energy to 2 decimals without trailing zeros (18.2, 19.99, 20)."""
    return f"{value:.2f}".rstrip("0").rstrip(".")


class BreakpointWatch:
    """The run's breakpoints and what their conditions remember between ticks."""

    def __init__(self) -> None:
        self.breakpoints: dict[int, Breakpoint] = {}
        self.next_id = 1
        self.started = False
        """Whether a tick was checked (the previous selection is known)."""
        self.previous_selected: str | None = None
        self.previous_energies: dict[str, float] = {}
        self.stretch = 0
        """Ticks in a row in which no goal progressed, up to the last checked tick."""
        self.recent: list[tuple[tuple[str, ...], str | None]] = []
        """(goals taking part, selected) of the stretch's last ticks (at most the largest
        window of a stuck or oscillation breakpoint)."""

    # --- the set of breakpoints ---------------------------------------------------------

    def add(self, spec: BreakpointSpec) -> Breakpoint:
        if len(self.breakpoints) >= MAX_BREAKPOINTS:
            raise ValueError(f"a run holds at most {MAX_BREAKPOINTS} breakpoints")
        breakpoint_ = Breakpoint(self.next_id, spec)
        self.breakpoints[breakpoint_.id] = breakpoint_
        self.next_id += 1
        return breakpoint_

    def remove(self, breakpoint_id: int) -> Breakpoint:
        """Remove one breakpoint (KeyError when there is none with this id)."""
        return self.breakpoints.pop(breakpoint_id)

    def listed(self) -> list[dict[str, Any]]:
        return [b.as_dict() for b in self.breakpoints.values()]

    # --- checking a tick ----------------------------------------------------------------

    def check(self, tick: Mapping[str, Any], *, default_window: int) -> list[Hit]:
        """The breakpoints `tick` (a tick record, `TickResult.as_dict()` keys) fires, in id
        order; remembers what the next check needs."""
        now = int(tick["tick"])
        selected: str | None = tick.get("selected")
        energies: Mapping[str, float] = tick.get("energies") or {}
        progressed = bool(tick.get("progressed"))
        taking_part = tuple(tick.get("taking_part") or ())
        self.stretch = 0 if progressed else self.stretch + 1
        keep = self._longest_window(default_window)
        if progressed or keep == 0:
            self.recent = []
        else:
            self.recent.append((taking_part, selected))
            del self.recent[: max(0, len(self.recent) - keep)]
        hits: list[Hit] = []
        for breakpoint_ in self.breakpoints.values():
            reason = self._reason(breakpoint_.spec, tick, selected, energies, default_window)
            if reason is not None:
                hits.append(Hit(breakpoint_.id, breakpoint_.spec.kind, now, reason))
        for hit in hits:
            fired = self.breakpoints[hit.id]
            self.breakpoints[hit.id] = Breakpoint(fired.id, fired.spec, fired.hits + 1)
        self.started = True
        self.previous_selected = selected
        self.previous_energies = {k: float(v) for k, v in energies.items()}
        return hits

    def _longest_window(self, default_window: int) -> int:
        windows = [
            b.spec.window or default_window
            for b in self.breakpoints.values()
            if isinstance(b.spec, NoProgress)
        ]
        return min(max(windows, default=0), MAX_WINDOW)

    def _reason(
        self,
        spec: BreakpointSpec,
        tick: Mapping[str, Any],
        selected: str | None,
        energies: Mapping[str, float],
        default_window: int,
    ) -> str | None:
        if isinstance(spec, GoalBreakpoint):
            return _goal_reason(spec, tick.get("goal_changes") or ())
        if isinstance(spec, SelectionChanged):
            if not self.started or selected == self.previous_selected:
                return None
            before, after = self.previous_selected or "nothing", selected or "nothing"
            return f"selection changed: {before} → {after}"
        if isinstance(spec, BehaviourSelected):
            if selected != spec.behaviour or self.previous_selected == selected:
                return None
            return f"{spec.behaviour} selected"
        if isinstance(spec, EnergyCrosses):
            return self._crossing(spec, energies)
        return self._no_progress(spec, default_window)

    def _crossing(self, spec: EnergyCrosses, energies: Mapping[str, float]) -> str | None:
        before = self.previous_energies.get(spec.behaviour)
        after = energies.get(spec.behaviour)
        if before is None or after is None:
            return None
        value = spec.value
        if before < value <= after and spec.direction in ("up", "either"):
            way = "upward"
        elif before >= value > after and spec.direction in ("down", "either"):
            way = "downward"
        else:
            return None
        return (
            f"energy of {spec.behaviour} crossed {value} {way}: "
            f"{_energy(before)} → {_energy(after)}"
        )

    def _no_progress(self, spec: NoProgress, default_window: int) -> str | None:
        window = min(spec.window or default_window, MAX_WINDOW)
        if self.stretch != window:
            return None
        recent = self.recent[-window:]
        stuck = detect_stuck(
            [()] * len(recent),
            [part for part, _ in recent],
            [selected for _, selected in recent],
            window=len(recent),
        )
        if spec.kind == "oscillation":
            if stuck.kind != "oscillation":
                return None
            return (
                f"oscillating for {window} ticks without progress between "
                f"{', '.join(stuck.behaviours[:4])}"
            )
        goals = ", ".join(stuck.goals) or "none"
        return (
            f"stuck: no goal progressed for {window} ticks "
            f"({stuck.kind}; goals taking part: {goals})"
        )

    # --- snapshots ----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        return {
            "breakpoints": [
                {"id": b.id, "spec": b.spec.model_dump(), "hits": b.hits}
                for b in self.breakpoints.values()
            ],
            "next_id": self.next_id,
            "started": self.started,
            "previous_selected": self.previous_selected,
            "previous_energies": dict(self.previous_energies),
            "stretch": self.stretch,
            "recent": [[list(part), selected] for part, selected in self.recent],
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        self.breakpoints = {
            int(item["id"]): Breakpoint(
                int(item["id"]), SPEC_ADAPTER.validate_python(item["spec"]), int(item["hits"])
            )
            for item in data.get("breakpoints", ())
        }
        self.next_id = int(data.get("next_id", 1))
        self.started = bool(data.get("started", False))
        self.previous_selected = data.get("previous_selected")
        self.previous_energies = {
            k: float(v) for k, v in dict(data.get("previous_energies", {})).items()
        }
        self.stretch = int(data.get("stretch", 0))
        self.recent = [(tuple(part), selected) for part, selected in data.get("recent", ())]


def _goal_reason(spec: GoalBreakpoint, changes: Sequence[Mapping[str, Any]]) -> str | None:
    wanted = _GOAL_CHANGE[spec.kind]
    for change in changes:
        if change.get("change") != wanted:
            continue
        if spec.goal is not None and change.get("goal") != spec.goal:
            continue
        if spec.kind == "goal_waiting":
            if change.get("status") != "new":
                continue
            return f"goal {change.get('goal')} waits for approval"
        if spec.kind == "goal_failed" and change.get("reason"):
            return f"goal {change.get('goal')} failed: {change.get('reason')}"
        return f"goal {change.get('goal')} {wanted}"
    return None
