"""Coalesced ticks: at most one ``tick`` event per interval for a client that shows only
the newest state (``GET /api/events?ticks=latest&every_ms=…``).

At 100 ticks a second every page paid for 100 events a second (receiving, parsing and
dispatching each, about 1 kB of JSON), though it repaints at most twice a second; on the
Network page that was most of its main thread (issue 9, item 7). A `TickCoalescer`
stands between one client's queue and its socket:

- a tick that comes at least ``every`` seconds after the last tick sent goes out at once;
- a tick that comes sooner is held (replacing a held one, whose per-tick happenings are
  merged into it, see `merge_ticks`) and goes out when its interval has passed;
- any other event first sends the held tick, then itself: the stream keeps the order of
  the full stream (ids only ever grow), and a ``goal``, ``network``, ``breakpoint`` or
  ``runner`` event never arrives before the tick it follows. Nothing but skipped ticks
  is left out or delayed.

So a client gets at most one tick per interval plus one before each other event that
followed a held tick, each the newest at its time. Replayed events (``Last-Event-ID``)
pass through the same coalescer, held, and the newest tick of the backlog goes out at its
end: a reconnecting client catches up with one tick per run of ticks it missed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

from app.web.broadcaster import Event, encode_event

MERGED_LISTS = ("faults", "succeeded")
"""Tick fields that list what happened in that tick: concatenated over skipped ticks
(`succeeded` in order of first appearance, once each)."""


def _union(lists: Iterable[Iterable[Any]]) -> list[Any]:
    """The items of `lists` in order of first appearance, each once."""
    seen: list[Any] = []
    for items in lists:
        for item in items:
            if item not in seen:
                seen.append(item)
    return seen


def merge_ticks(ticks: list[dict[str, Any]]) -> dict[str, Any]:
    """The newest of `ticks` (oldest first) carrying what happened in all of them.

    State fields (energies, position, path, state, selected, contributions, avoided,
    subnetworks, executed) are the newest tick's; ``faults`` (injected that tick) are
    all of them in order; ``learned`` goals and behaviours and ``succeeded`` high-level
    behaviours are the union in order of first appearance.
    """
    newest = ticks[-1]
    if len(ticks) == 1:
        return newest
    merged = dict(newest)
    faults = [fault for tick in ticks for fault in tick.get("faults") or []]
    if faults or "faults" in newest:
        merged["faults"] = faults
    learned = [tick.get("learned") or {} for tick in ticks]
    if any(learned):
        merged["learned"] = {
            "goals": _union(item.get("goals") or [] for item in learned),
            "behaviours": _union(item.get("behaviours") or [] for item in learned),
        }
    succeeded = _union(tick.get("succeeded") or [] for tick in ticks)
    if succeeded:
        merged["succeeded"] = succeeded
    return merged


class TickCoalescer:
    """One client's coalescing of ``tick`` events to one per `every` seconds (see the
    module documentation); `feed` and `flush` return the frames to send now."""

    def __init__(self, every: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.every = every
        self._clock = clock
        self._held: list[Event] = []
        self._sent_at = -float("inf")

    def until_due(self) -> float | None:
        """Seconds until the held tick must go out (0 when overdue), None when none is."""
        if not self._held:
            return None
        return max(0.0, self._sent_at + self.every - self._clock())

    def feed(self, event: Event, *, hold: bool = False) -> list[bytes]:
        """The frames to send now that `event` came (none for a tick held back); `hold`
        holds even a tick that is due (a replayed backlog, flushed at its end)."""
        if event.name != "tick":
            return [*self.flush(), event.frame]
        now = self._clock()
        if not hold and not self._held and now >= self._sent_at + self.every:
            self._sent_at = now
            return [event.frame]
        self._held.append(event)
        return []

    def flush(self) -> list[bytes]:
        """The held tick (merged), or nothing."""
        if not self._held:
            return []
        held, self._held = self._held, []
        self._sent_at = self._clock()
        newest = held[-1]
        merged = merge_ticks([event.data for event in held])
        if merged is newest.data or merged == newest.data:
            return [newest.frame]
        return [encode_event("tick", newest.id, merged)]
