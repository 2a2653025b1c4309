"""`TickCoalescer` and `merge_ticks` on hand-made events and a hand-driven clock."""

from __future__ import annotations

import json
from typing import Any

from app.web.broadcaster import Event, encode_event
from app.web.coalescing import TickCoalescer, merge_ticks


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def event(event_id: int, name: str, data: dict[str, Any]) -> Event:
    return Event(event_id, name, data, encode_event(name, event_id, data))


def tick(n: int, **fields: Any) -> Event:
    data = {"tick": n, "energies": {"A": float(n)}, "faults": [], "learned": {}, **fields}
    return event(100 + n, "tick", data)


def decoded(frame: bytes) -> tuple[int, str, dict[str, Any]]:
    fields = dict(line.split(": ", 1) for line in frame.decode().strip().splitlines())
    return int(fields["id"]), fields["event"], json.loads(fields["data"])


def test_feed_when_ticks_faster_than_interval_then_first_at_once_rest_held_newest_due() -> None:
    clock = Clock()
    coalescer = TickCoalescer(0.1, clock)
    assert coalescer.until_due() is None
    assert coalescer.feed(tick(1)) == [tick(1).frame]
    clock.now = 0.03
    assert coalescer.feed(tick(2)) == []
    clock.now = 0.06
    assert coalescer.feed(tick(3)) == []
    assert coalescer.until_due() == 0.1 - 0.06
    clock.now = 0.1
    assert coalescer.until_due() == 0.0
    assert [decoded(f)[2]["tick"] for f in coalescer.flush()] == [3]
    assert coalescer.until_due() is None and coalescer.flush() == []
    # The next interval starts at the flush: a tick 50 ms later is held again.
    clock.now = 0.15
    assert coalescer.feed(tick(4)) == []
    clock.now = 0.25
    assert coalescer.feed(tick(5)) == [] and coalescer.until_due() == 0.0
    # A tick after a quiet interval goes out at once.
    coalescer.flush()
    clock.now = 1.0
    assert coalescer.feed(tick(6)) == [tick(6).frame]


def test_feed_when_other_event_then_held_tick_first_then_event_ids_growing() -> None:
    clock = Clock()
    coalescer = TickCoalescer(10.0, clock)
    coalescer.feed(tick(1))
    assert coalescer.feed(tick(2)) == [] and coalescer.feed(tick(3)) == []
    goal = event(104, "goal", {"change": "discovered"})
    frames = coalescer.feed(goal)
    assert [decoded(f)[:2] for f in frames] == [(103, "tick"), (104, "goal")]
    assert frames[0] == tick(3).frame  # nothing to merge: the shared bytes
    # With nothing held, another event goes out alone.
    assert coalescer.feed(event(105, "runner", {})) == [event(105, "runner", {}).frame]


def test_flush_when_skipped_ticks_had_faults_learned_succeeded_then_merged_into_newest() -> None:
    coalescer = TickCoalescer(10.0, Clock())
    coalescer.feed(tick(1, faults=[{"type": "x"}]))
    coalescer.feed(tick(2, faults=[{"type": "action_failure", "behaviour": "A"}]))
    coalescer.feed(tick(3, learned={"goals": ["G"], "behaviours": ["B"]}, succeeded=["H / A"]))
    coalescer.feed(
        tick(
            4,
            faults=[{"type": "tag_failure", "object": "O"}],
            learned={"goals": ["G2"], "behaviours": ["B"]},
        )
    )
    [frame] = coalescer.flush()
    event_id, name, data = decoded(frame)
    assert (event_id, name, data["tick"], data["energies"]) == (104, "tick", 4, {"A": 4.0})
    # Tick 1 went out by itself; 2 to 4 are folded into 4.
    assert data["faults"] == [
        {"type": "action_failure", "behaviour": "A"},
        {"type": "tag_failure", "object": "O"},
    ]
    assert data["learned"] == {"goals": ["G", "G2"], "behaviours": ["B"]}
    assert data["succeeded"] == ["H / A"]


def test_feed_when_hold_then_even_a_due_tick_waits_for_flush() -> None:
    coalescer = TickCoalescer(0.1, Clock())
    assert coalescer.feed(tick(1), hold=True) == []
    assert coalescer.feed(tick(2), hold=True) == []
    assert [decoded(f)[0] for f in coalescer.flush()] == [102]


def test_merge_ticks_when_one_tick_then_it_unchanged() -> None:
    data = tick(1, faults=[{"type": "x"}]).data
    assert merge_ticks([data]) is data
    older = tick(1).data
    assert merge_ticks([older, data]) == data
