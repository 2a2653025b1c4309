"""Goal progress, failure and retry (`app.agent.progress`), with hand-computed ticks."""

from __future__ import annotations

from app.agent.progress import (
    ACTION_RETRIES,
    GoalView,
    ProgressTracker,
    longest_path_estimate,
    stuck_window,
)
from app.sim.grid import parse_map

INF = float("inf")


def view(
    distance: float,
    *,
    status: str = "active",
    serving: frozenset[str] = frozenset({"Go to Charger", "Charge"}),
    found: int = 1,
    explores: bool = False,
) -> GoalView:
    return GoalView(
        name="Charge Battery",
        condition="Battery Charged",
        status=status,
        takes_part=status == "active",
        distance=distance,
        reachable=distance < INF,
        serving=serving,
        found=found,
        explores=explores,
    )


def test_tracker_when_distance_flat_and_tried_then_fails_after_f_ticks_and_retries_by_backoff() -> (
    None
):
    tracker = ProgressTracker(10)
    status = "active"
    events: list[tuple[int, str, str]] = []
    for tick in range(1, 60):
        verdict = tracker.update(
            tick,
            [view(5, status=status)],
            selected="Charge",
            action_failed=False,
            message="",
            unknown=0,
        )
        for _name, reason in verdict.fail:
            events.append((tick, "failed", reason))
            status = "failed"
        for _name, why in verdict.retry:
            events.append((tick, "retried", why))
            status = "active"
    # progress at tick 1 (first seen: learned); no record since: fails at 1 + F = 11;
    # back-off F·2^0 = 10 -> retried at 21 (the record restarts at d = 5, no progress);
    # fails at 21 + F = 31; back-off F·2^1 = 20 -> retried at 51
    assert [(t, e) for t, e, _ in events] == [
        (11, "failed"),
        (21, "retried"),
        (31, "failed"),
        (51, "retried"),
    ]
    assert events[0][2] == "no progress for 10 ticks (distance 5)"
    assert events[1][2] == "back-off of 10 ticks over"
    assert events[3][2] == "back-off of 20 ticks over"


def test_tracker_when_distance_reaches_new_records_then_progress_and_no_failure() -> None:
    tracker = ProgressTracker(6)
    distances = [6, 5, 6, 5, 6, 5, 4, 5, 4, 3]
    progressed = []
    for tick, d in enumerate(distances, start=1):
        verdict = tracker.update(
            tick, [view(d)], selected="Charge", action_failed=False, message="", unknown=0
        )
        assert not verdict.fail
        progressed.append(bool(verdict.progressed))
    # records: 6 (first), 5, 4, 3; the 5, 6, 5 in between are no progress
    assert progressed == [True, True, False, False, False, False, True, False, False, True]


def test_tracker_when_oscillating_between_two_distances_then_fails() -> None:
    tracker = ProgressTracker(4)
    failed_at = None
    for tick in range(1, 20):
        verdict = tracker.update(
            tick,
            [view(5 + tick % 2)],
            selected="Charge",
            action_failed=False,
            message="",
            unknown=0,
        )
        if verdict.fail:
            failed_at = tick
            break
    # 6 at tick 1 (record), 5 at tick 2 (record), then 6, 5, 6, 5: fails at 2 + 4 = 6
    assert failed_at == 6


def test_tracker_when_goal_only_waits_then_never_fails() -> None:
    tracker = ProgressTracker(4)
    for tick in range(1, 30):
        verdict = tracker.update(
            tick,
            [view(5)],
            selected="Move to Unexplored",
            action_failed=False,
            message="",
            unknown=0,
        )
        assert not verdict.fail


def test_tracker_when_failed_goal_learns_a_behaviour_then_retried_at_once() -> None:
    tracker = ProgressTracker(4)
    status = "active"
    tick = 0
    while status == "active":
        tick += 1
        if tracker.update(
            tick, [view(INF)], selected="Charge", action_failed=False, message="", unknown=0
        ).fail:
            status = "failed"
    more = frozenset({"Go to Charger", "Charge", "Switch Mains On"})
    verdict = tracker.update(
        tick + 1,
        [view(3, status="failed", serving=more)],
        selected=None,
        action_failed=False,
        message="",
        unknown=0,
    )
    assert verdict.retry == (("Charge Battery", "learned something that serves it"),)


def test_tracker_when_action_fails_repeatedly_then_its_goal_fails() -> None:
    tracker = ProgressTracker(100)
    reasons = []
    for tick in range(1, ACTION_RETRIES + 1):
        verdict = tracker.update(
            tick,
            [view(5)],
            selected="Go to Charger",
            action_failed=True,
            message="no known path",
            unknown=0,
        )
        reasons += [r for _g, r in verdict.fail]
    assert reasons == [f"Go to Charger failed {ACTION_RETRIES} times in a row: no known path"]


def fail_action(tracker: ProgressTracker, first: int, *, alternative: bool) -> list[str]:
    reasons: list[str] = []
    for tick in range(first, first + ACTION_RETRIES):
        verdict = tracker.update(
            tick,
            [view(5)],
            selected="Charge",
            action_failed=True,
            message="jammed",
            unknown=0,
            alternative=lambda _b: alternative,
        )
        reasons += [r for _g, r in verdict.fail]
    assert verdict.suspend == ("Charge",)
    return reasons


def test_tracker_when_action_fails_repeatedly_then_suspended_w_then_2w_ticks() -> None:
    """W = 100: suspended from tick 4 (after failures at 1, 2, 3) to 103, free at 104; the
    second time (failures at 200–202) for 2W = 200 ticks, free at 403."""
    tracker = ProgressTracker(100)
    assert fail_action(tracker, 1, alternative=True) == []  # another way: its goal goes on
    assert tracker.suspended_at(4) == {"Charge": 104}
    assert tracker.suspended_at(103) == {"Charge": 104}
    assert tracker.suspended_at(104) == {}
    snapshot = tracker.to_data()
    restored = ProgressTracker(100)
    restored.load_data(snapshot)
    assert restored.suspended == tracker.suspended and restored.suspensions == {"Charge": 1}
    reasons = fail_action(tracker, 200, alternative=False)
    assert reasons == [f"Charge failed {ACTION_RETRIES} times in a row: jammed"]
    assert tracker.suspended_at(202) == {"Charge": 403}
    assert tracker.suspended_at(403) == {}


def test_tracker_when_exploring_goal_then_progress_is_the_map() -> None:
    tracker = ProgressTracker(4)
    unknown = [100, 90, 90, 80]
    flags = []
    for tick, u in enumerate(unknown, start=1):
        verdict = tracker.update(
            tick,
            [view(1, explores=True, serving=frozenset({"Move to Unexplored"}))],
            selected="Move to Unexplored",
            action_failed=False,
            message="",
            unknown=u,
        )
        flags.append(bool(verdict.progressed))
    assert flags == [True, True, False, True]


def test_tracker_when_snapshotted_then_restored_exactly() -> None:
    tracker = ProgressTracker(5)
    for tick in range(1, 4):
        tracker.update(
            tick, [view(5)], selected="Charge", action_failed=True, message="x", unknown=3
        )
    copy = ProgressTracker(5)
    copy.load_data(tracker.to_data())
    assert copy.to_data() == tracker.to_data()


CORRIDOR = """
2 2 2 2 2 2 2
2 9 0 0 0 0 2
2 2 2 2 2 0 2
2 2 2 2 2 0 2
2 2 2 2 2 2 2
"""


def test_stuck_window_when_corridor_then_twice_its_length_at_least_minimum() -> None:
    parsed = parse_map(CORRIDOR)
    # floor: (1,1)..(5,1) then (5,2), (5,3): the longest shortest path is 4 + 2 = 6
    assert longest_path_estimate(parsed.grid, parsed.robot) == 6
    assert stuck_window(parsed.grid, parsed.robot) == 20  # max(20, 2 · 6)


def test_tracker_when_robot_idles_and_goal_unreachable_then_fails_after_f_ticks_saying_so() -> None:
    tracker = ProgressTracker(6)
    failed: list[tuple[int, str]] = []
    for tick in range(1, 20):
        verdict = tracker.update(
            tick, [view(INF)], selected=None, action_failed=False, message="", unknown=0
        )
        failed.extend((tick, reason) for _name, reason in verdict.fail)
        if failed:
            break
    # first seen at tick 1 (learned: its record starts there); idle ticks 2..7 count 1
    # each, so at tick 1 + F = 7 it has 6 ticks without progress and effort 6 ≥ F/2
    assert failed == [
        (
            7,
            "no progress for 6 ticks (distance no chain of known behaviours, "
            "the robot idle in 6 of them)",
        )
    ]


def test_tracker_when_idle_ticks_interleave_with_progress_then_no_failure() -> None:
    tracker = ProgressTracker(4)
    for tick in range(1, 30):
        verdict = tracker.update(
            tick,
            [view(30 - tick // 2)],  # a new record at every even tick
            selected=None if tick % 2 else "Go to Charger",
            action_failed=False,
            message="",
            unknown=0,
        )
        assert not verdict.fail
