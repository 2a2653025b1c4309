"""Breakpoint conditions on hand-made tick sequences (`app.agent.breakpoints`)."""

from __future__ import annotations

from typing import Any

import pytest
from pydantic import ValidationError

from app.agent.breakpoints import MAX_BREAKPOINTS, SPEC_ADAPTER, BreakpointWatch


def tick(
    n: int,
    selected: str | None = None,
    *,
    energies: dict[str, float] | None = None,
    changes: list[dict[str, Any]] | None = None,
    progressed: tuple[str, ...] = (),
    taking_part: tuple[str, ...] = ("Bake Cake",),
) -> dict[str, Any]:
    return {
        "tick": n,
        "selected": selected,
        "energies": energies or {},
        "goal_changes": changes or [],
        "progressed": progressed,
        "taking_part": taking_part,
    }


def watch(*specs: dict[str, Any]) -> BreakpointWatch:
    w = BreakpointWatch()
    for spec in specs:
        w.add(SPEC_ADAPTER.validate_python(spec))
    return w


def run(w: BreakpointWatch, ticks: list[dict[str, Any]], window: int = 80) -> list[list[str]]:
    """The reasons of the hits of each tick."""
    return [[h.reason for h in w.check(t, default_window=window)] for t in ticks]


def test_behaviour_selected_fires_when_it_becomes_selected_not_while_it_stays() -> None:
    w = watch({"kind": "behaviour_selected", "behaviour": "Go to Eggs"})
    hits = run(
        w,
        [
            tick(1, "Explore"),
            tick(2, "Go to Eggs"),
            tick(3, "Go to Eggs"),
            tick(4, "Pick up Eggs"),
            tick(5, "Go to Eggs"),
        ],
    )
    assert hits == [[], ["Go to Eggs selected"], [], [], ["Go to Eggs selected"]]
    assert w.listed()[0]["hits"] == 2


def test_behaviour_selected_on_the_first_tick_fires() -> None:
    w = watch({"kind": "behaviour_selected", "behaviour": "Explore"})
    assert run(w, [tick(1, "Explore")]) == [["Explore selected"]]


def test_selection_changed_fires_on_every_change_but_not_on_the_first_tick() -> None:
    w = watch({"kind": "selection_changed"})
    hits = run(w, [tick(1, "A"), tick(2, "A"), tick(3, "B"), tick(4, None), tick(5, None)])
    assert hits == [[], [], ["selection changed: A → B"], ["selection changed: B → nothing"], []]


def test_energy_crossing_upward_downward_and_either() -> None:
    up = watch({"kind": "energy_crosses", "behaviour": "Bake", "value": 20, "direction": "up"})
    down = watch({"kind": "energy_crosses", "behaviour": "Bake", "value": 20, "direction": "down"})
    either = watch({"kind": "energy_crosses", "behaviour": "Bake", "value": 20})
    energies = [18.2, 21.4, 25.0, 20.0, 19.99, 20.0]
    ticks = [tick(i + 1, energies={"Bake": e}) for i, e in enumerate(energies)]
    up_hits = run(up, ticks)
    down_hits = run(down, [dict(t) for t in ticks])
    either_hits = run(either, [dict(t) for t in ticks])
    crossed_up = "energy of Bake crossed 20.0 upward: 18.2 → 21.4"
    again_up = "energy of Bake crossed 20.0 upward: 19.99 → 20"
    assert up_hits == [[], [crossed_up], [], [], [], [again_up]]
    # 25 → 20 stays at the value (e ≥ v): not below it; 20 → 19.99 goes below
    assert down_hits == [[], [], [], [], ["energy of Bake crossed 20.0 downward: 20 → 19.99"], []]
    assert [len(h) for h in either_hits] == [0, 1, 0, 0, 1, 1]


def test_energy_crossing_needs_the_energy_in_both_ticks() -> None:
    w = watch({"kind": "energy_crosses", "behaviour": "Bake", "value": 5})
    hits = run(
        w,
        [tick(1, energies={}), tick(2, energies={"Bake": 9.0}), tick(3, energies={"Bake": 1.0})],
    )
    assert hits == [[], [], ["energy of Bake crossed 5.0 downward: 9 → 1"]]


def test_goal_breakpoints_match_their_change_and_optional_goal() -> None:
    discovered = {"goal": "Bake Cake", "change": "discovered", "status": "active"}
    waiting = {"goal": "Wash Up", "change": "discovered", "status": "new"}
    completed = {"goal": "Bake Cake", "change": "completed", "status": "completed"}
    failed = {"goal": "Post Letter", "change": "failed", "status": "failed", "reason": "no way"}
    w = watch(
        {"kind": "goal_discovered"},
        {"kind": "goal_waiting"},
        {"kind": "goal_completed", "goal": "Wash Up"},
        {"kind": "goal_completed", "goal": "Bake Cake"},
        {"kind": "goal_failed"},
    )
    hits = run(
        w,
        [
            tick(1, changes=[discovered]),
            tick(2, changes=[waiting]),
            tick(3, changes=[completed]),
            tick(4, changes=[failed]),
            tick(5),
        ],
    )
    assert hits == [
        ["goal Bake Cake discovered"],
        ["goal Wash Up discovered", "goal Wash Up waits for approval"],
        ["goal Bake Cake completed"],
        ["goal Post Letter failed: no way"],
        [],
    ]


def test_stuck_fires_once_at_the_windows_tick_and_again_after_progress() -> None:
    w = watch({"kind": "stuck", "window": 3})
    ticks = [
        tick(1, "A", progressed=("Bake Cake",)),
        tick(2, "A"),
        tick(3, "A"),
        tick(4, "A"),  # 3 ticks without progress: 2, 3, 4
        tick(5, "A"),
        tick(6, "A", progressed=("Bake Cake",)),
        tick(7, "A"),
        tick(8, "A"),
        tick(9, "A"),
    ]
    hits = run(w, ticks)
    expected = "stuck: no goal progressed for 3 ticks (no_progress; goals taking part: Bake Cake)"
    assert [i + 1 for i, h in enumerate(hits) if h] == [4, 9]
    assert hits[3] == [expected]


def test_stuck_uses_the_default_window_and_names_idle() -> None:
    w = watch({"kind": "stuck"})
    hits = run(w, [tick(i, None, taking_part=()) for i in range(1, 6)], window=4)
    assert hits[3] == ["stuck: no goal progressed for 4 ticks (idle; goals taking part: none)"]
    assert [bool(h) for h in hits] == [False, False, False, True, False]


def test_oscillation_fires_only_when_the_stretch_switches() -> None:
    switching = watch({"kind": "oscillation", "window": 4})
    steady = watch({"kind": "oscillation", "window": 4})
    names = ["Go to Kitchen", "Go to Flour"] * 3
    hits = run(switching, [tick(i + 1, n) for i, n in enumerate(names)])
    assert hits[3] == [
        "oscillating for 4 ticks without progress between Go to Kitchen, Go to Flour"
    ]
    assert [bool(h) for h in hits] == [False, False, False, True, False, False]
    assert not any(run(steady, [tick(i, "Go to Flour") for i in range(1, 7)]))


def test_the_watch_round_trips_through_its_data_mid_stretch() -> None:
    spec = {"kind": "oscillation", "window": 4}
    names = ["A", "B"] * 3
    whole = watch(spec, {"kind": "energy_crosses", "behaviour": "A", "value": 1.0})
    ticks = [tick(i + 1, n, energies={"A": float(i)}) for i, n in enumerate(names)]
    expected = run(whole, ticks)
    first = watch(spec, {"kind": "energy_crosses", "behaviour": "A", "value": 1.0})
    got = run(first, ticks[:2])
    second = BreakpointWatch()
    second.load_data(first.to_data())
    got += run(second, ticks[2:])
    assert got == expected
    assert any(got)


def test_ids_count_up_and_remove_names_the_missing_id() -> None:
    w = watch({"kind": "selection_changed"}, {"kind": "stuck"})
    assert [b["id"] for b in w.listed()] == [1, 2]
    w.remove(1)
    w.add(SPEC_ADAPTER.validate_python({"kind": "stuck"}))
    assert [b["id"] for b in w.listed()] == [2, 3]
    with pytest.raises(KeyError):
        w.remove(1)


def test_a_run_holds_a_bounded_number_of_breakpoints() -> None:
    w = BreakpointWatch()
    spec = SPEC_ADAPTER.validate_python({"kind": "selection_changed"})
    for _ in range(MAX_BREAKPOINTS):
        w.add(spec)
    with pytest.raises(ValueError, match="at most"):
        w.add(spec)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"kind": "nope"}, "does not match any of the expected tags"),
        ({"kind": "behaviour_selected"}, "Field required"),
        ({"kind": "energy_crosses", "behaviour": "B", "value": float("inf")}, "finite"),
        ({"kind": "energy_crosses", "behaviour": "B", "value": 1, "direction": "sideways"}, "'up'"),
        ({"kind": "stuck", "window": 1}, "greater than or equal to 2"),
        ({"kind": "selection_changed", "behaviour": "B"}, "Extra inputs"),
        ({"kind": "behaviour_selected", "behaviour": ""}, "at least 1 character"),
    ],
)
def test_specs_are_validated(spec: dict[str, Any], message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        SPEC_ADAPTER.validate_python(spec)
