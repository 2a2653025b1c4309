"""Stuck runs: no goal taking part progressed for W ticks (`app.agent.progress`).

A tick *advances* when at least one goal progressed in it (`TickResult.progressed`:
its distance reached a new record, it learned something that serves it, the map it
explores grew, or it was completed). A run is **stuck** over a stretch of ≥ W ticks
that advanced nothing; the stretch reported is the one that lasts until the end of the
run if there is one (that is what decides whether a failed run was stuck at its tick
limit), else the longest. Its `kind`:

- `oscillation`: the selection keeps switching between behaviours (at least half of the
  consecutive pairs differ, as in `app.experiments.oscillation`), figure 5-5's failure;
- `idle`: nothing was selected (no goal takes part, for example every one failed);
- `no_progress`: anything else (a slow loop, one behaviour failing over and over).

W is the agent's `stuck_window`: twice the longest shortest path of the map
(`app.agent.progress.stuck_window`).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from app.experiments.oscillation import DEFAULT_MIN_SWITCH_RATIO


@dataclass(frozen=True)
class Stuck:
    detected: bool
    since: int | None = None
    """The first tick of the stretch (1-based)."""
    length: int = 0
    until_end: bool = False
    goals: tuple[str, ...] = ()
    """The goals taking part during the stretch."""
    behaviours: tuple[str, ...] = ()
    """The behaviours selected in it, most often selected first."""
    kind: str | None = None
    window: int = 0

    def as_dict(self) -> dict[str, object]:
        return {
            "detected": self.detected,
            "since": self.since,
            "length": self.length,
            "until_end": self.until_end,
            "goals": list(self.goals),
            "behaviours": list(self.behaviours),
            "kind": self.kind,
            "window": self.window,
        }


def detect_stuck(
    progressed: Sequence[Sequence[str]],
    taking_part: Sequence[Sequence[str]],
    selected: Sequence[str | None],
    *,
    window: int,
) -> Stuck:
    """The stuck stretch of a run (module docstring); index i is tick i + 1."""
    n = len(progressed)
    if not len(taking_part) == len(selected) == n:
        raise ValueError("progressed, taking_part and selected need one entry per tick")
    stretches: list[tuple[int, int]] = []
    start = 0
    for end in range(n + 1):
        if end < n and not progressed[end]:
            continue
        if end - start >= window:
            stretches.append((start, end))
        start = end + 1
    if not stretches:
        return Stuck(False, window=window)
    last = stretches[-1]
    start, end = last if last[1] == n else max(stretches, key=lambda s: (s[1] - s[0], -s[0]))
    picked = selected[start:end]
    counts = Counter(s for s in picked if s is not None)
    switches = sum(1 for a, b in zip(picked, picked[1:], strict=False) if a != b)
    if not counts:
        kind = "idle"
    elif len(counts) >= 2 and switches >= DEFAULT_MIN_SWITCH_RATIO * (len(picked) - 1):
        kind = "oscillation"
    else:
        kind = "no_progress"
    goals = tuple(dict.fromkeys(g for tick in taking_part[start:end] for g in tick))
    return Stuck(
        detected=True,
        since=start + 1,
        length=end - start,
        until_end=end == n,
        goals=goals,
        behaviours=tuple(name for name, _ in counts.most_common()),
        kind=kind,
        window=window,
    )
