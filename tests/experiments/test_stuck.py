"""Stuck detection over a run's per-tick progress (`app.experiments.stuck`), by hand."""

from __future__ import annotations

import pytest

from app.experiments.stuck import detect_stuck


def test_detect_stuck_when_nothing_progresses_to_the_end_then_oscillation_until_end() -> None:
    progressed = [("G",), (), (), (), ()]
    selected = ["A", "A", "B", "A", "B"]
    stuck = detect_stuck(progressed, [("G",)] * 5, selected, window=3)
    # ticks 2..5 advanced nothing (4 ≥ W = 3); A, B, A, B switch every tick
    assert stuck.as_dict() == {
        "detected": True,
        "since": 2,
        "length": 4,
        "until_end": True,
        "goals": ["G"],
        "behaviours": ["A", "B"],
        "kind": "oscillation",
        "window": 3,
    }


def test_detect_stuck_when_stall_shorter_than_window_then_not_detected() -> None:
    progressed = [("G",), (), (), ("G",), ()]
    stuck = detect_stuck(progressed, [("G",)] * 5, ["A"] * 5, window=3)
    assert not stuck.detected and stuck.since is None


def test_detect_stuck_when_stall_in_the_middle_then_longest_and_not_until_end() -> None:
    progressed = [(), (), (), ("G",), (), (), ("G",)]
    stuck = detect_stuck(progressed, [("G",)] * 7, ["A"] * 7, window=2)
    assert (stuck.since, stuck.length, stuck.until_end, stuck.kind) == (1, 3, False, "no_progress")


def test_detect_stuck_when_a_stall_reaches_the_end_then_it_is_reported_before_a_longer_one() -> (
    None
):
    progressed = [(), (), (), (), ("G",), (), ()]
    stuck = detect_stuck(progressed, [()] * 7, [None] * 7, window=2)
    assert (stuck.since, stuck.length, stuck.until_end, stuck.kind) == (6, 2, True, "idle")


def test_detect_stuck_when_lengths_differ_then_value_error() -> None:
    with pytest.raises(ValueError):
        detect_stuck([()], [], [None], window=1)
