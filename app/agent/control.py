"""A person's control of the run: behaviours forced or forbidden for N ticks, and the
breakpoints (`app.agent.breakpoints`); after RHBP's ForceStart (Hrabia et al. 2015).

- **Forbid** B for N ticks: B cannot be selected (the engine treats it as not executable
  for the selection; it still spreads and receives energy as before, so the network's
  state is not disturbed by the ban, only the choice).
- **Force** B for N ticks: in each of them B is selected, and its action run, as soon as
  it is executable in the decision state (the engine spreads one iteration, so energies
  move on as usual, and selects B with the reset policy applied to it); in a tick in
  which B is not executable (or not in the network) the network decides as usual and
  the tick's record says the force waited (``control.waiting``). One behaviour is forced
  at a time: forcing another replaces it. Forcing B lifts a ban on B, forbidding B lifts
  its force.

A behaviour not learned yet may be forced or forbidden: it takes effect once the robot
learns it (a tag may teach a behaviour and make it selected in the same tick).

Every tick counts down, whether the forced behaviour ran or not: "for N ticks" is N ticks
of the run, so a force of a behaviour that never becomes executable ends by itself. The
counts are part of the agent's snapshot, so a restart and a replay of the journal give
the same run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from app.agent.breakpoints import BreakpointWatch

MAX_TICKS = 100_000
"""Longest force or ban."""


class Control:
    """Forced and forbidden behaviours with their remaining ticks, and the breakpoints."""

    def __init__(self) -> None:
        self.forced: dict[str, int] = {}
        """At most one behaviour → ticks left."""
        self.forbidden: dict[str, int] = {}
        self.breakpoints = BreakpointWatch()

    @staticmethod
    def _ticks(ticks: int) -> int:
        if isinstance(ticks, bool) or not isinstance(ticks, int) or not 1 <= ticks <= MAX_TICKS:
            raise ValueError(f"ticks must be a whole number from 1 to {MAX_TICKS}")
        return ticks

    def force(self, behaviour: str, ticks: int) -> None:
        self.forced = {behaviour: self._ticks(ticks)}
        self.forbidden.pop(behaviour, None)

    def forbid(self, behaviour: str, ticks: int) -> None:
        self.forbidden[behaviour] = self._ticks(ticks)
        self.forced.pop(behaviour, None)

    def release(self, behaviour: str) -> None:
        """End a force or a ban of `behaviour` now (KeyError when it has neither)."""
        if behaviour not in self.forced and behaviour not in self.forbidden:
            raise KeyError(behaviour)
        self.forced.pop(behaviour, None)
        self.forbidden.pop(behaviour, None)

    @property
    def forced_behaviour(self) -> str | None:
        return next(iter(self.forced), None)

    def count_down(self) -> None:
        """One tick has passed: forces and bans with no tick left end."""
        self.forced = {k: v - 1 for k, v in self.forced.items() if v > 1}
        self.forbidden = {k: v - 1 for k, v in self.forbidden.items() if v > 1}

    def view(self) -> dict[str, Any]:
        """What is forced and forbidden, with the ticks left (GUI, tick records)."""
        return {
            "forced": [{"behaviour": k, "ticks": v} for k, v in self.forced.items()],
            "forbidden": [{"behaviour": k, "ticks": v} for k, v in sorted(self.forbidden.items())],
        }

    def to_data(self) -> dict[str, Any]:
        return {
            "forced": dict(self.forced),
            "forbidden": dict(self.forbidden),
            "breakpoints": self.breakpoints.to_data(),
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        self.forced = {str(k): int(v) for k, v in dict(data.get("forced", {})).items()}
        self.forbidden = {str(k): int(v) for k, v in dict(data.get("forbidden", {})).items()}
        self.breakpoints.load_data(data.get("breakpoints", {}))
