"""Injected faults (app.sim.faults, table 3-1): seeded, counted, and harmless when off."""

from __future__ import annotations

import json

from app.sim.faults import FaultInjector, FaultRates
from app.sim.grid import parse_map
from app.sim.world import Action, ActionType, GridWorld, ObjectSpec, WorldConfig

MAP = """
2 2 2 2 2 2
2 9 0 4 0 2
2 0 0 0 0 2
2 2 2 2 2 2
"""


def world(rates: FaultRates) -> GridWorld:
    parsed = parse_map(MAP)
    assert parsed.robot is not None
    sugar = ObjectSpec("sugar", "Sugar", cell=parsed.markers["4"][0], marker="4")
    w = GridWorld(WorldConfig(parsed.grid, parsed.robot, (sugar,)), faults=rates)
    w.reset(0)
    return w


def test_injector_when_rates_zero_then_never_draws_and_counts_nothing() -> None:
    injector = FaultInjector(FaultRates(), seed=5)
    before = injector.rng.getstate()
    assert not injector.action_fails("Go to Sugar")
    assert not injector.detection_fails("sugar")
    assert injector.read_tag("sugar", {"id": "sugar"}) == {"id": "sugar"}
    assert injector.rng.getstate() == before
    assert injector.counts == {"action_failure": 0, "detection_failure": 0, "tag_failure": 0}
    assert injector.collect() == []


def test_injector_when_same_seed_then_same_faults_and_counted_by_kind() -> None:
    rates = FaultRates(action_failure=0.3)

    def draws(seed: int) -> list[bool]:
        injector = FaultInjector(rates, seed)
        out = [injector.action_fails("Mix") for _ in range(200)]
        assert injector.counts["action_failure"] == sum(out)
        assert len(injector.collect()) == sum(out)
        return out

    assert draws(1) == draws(1) != draws(2)
    assert 30 < sum(draws(1)) < 90  # 0.3 of 200 = 60


def test_injector_when_behaviour_has_its_own_rate_then_it_wins_matched_by_normal_form() -> None:
    injector = FaultInjector(
        FaultRates(action_failure=0.0, action_failure_by_behaviour={"pick up  CRATE": 1.0}), 0
    )
    assert injector.action_fails("Pick up Crate")
    assert not injector.action_fails("Go to Crate")
    assert injector.collect() == [{"type": "action_failure", "behaviour": "Pick up Crate"}]


def test_read_tag_when_corrupted_then_bytes_that_never_parse_as_json() -> None:
    tag = {"id": "sugar", "goals": [{"name": "Sweeten"}]}
    injector = FaultInjector(FaultRates(tag_failure=1.0), seed=0)
    for _ in range(300):
        raw = injector.read_tag("sugar", tag)
        assert isinstance(raw, bytes) and raw.endswith(b"\xff")
        try:
            json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError):
            continue
        raise AssertionError(f"corrupt tag parsed: {raw!r}")
    assert injector.counts["tag_failure"] == 300


def test_step_when_action_fault_then_nothing_but_the_tick_changes() -> None:
    w = world(FaultRates())
    result = w.step(Action(ActionType.GO_TO, "Sugar"), fault=True)
    assert not result.ok and "injected fault" in result.message
    assert result.state.robot == (1, 1) and result.state.tick == 1


def test_sense_when_detection_always_fails_then_object_and_its_cell_stay_unknown() -> None:
    w = world(FaultRates(detection_failure=1.0))
    for _ in range(3):
        w.step(Action(ActionType.EXPLORE))
    assert "sugar" not in w.memory.objects
    assert w.memory.value((3, 1)) == 0  # its cell was never recorded
    assert w.faults.counts["detection_failure"] >= 1
    seen = world(FaultRates())
    seen.step(Action(ActionType.EXPLORE))
    assert "sugar" in seen.memory.objects


def test_snapshot_when_faults_on_then_stream_and_counts_continue_exactly() -> None:
    w = world(FaultRates(detection_failure=0.5, action_failure=0.5))
    w.step(Action(ActionType.EXPLORE))
    data = json.loads(json.dumps(w.to_data()))
    copy = world(FaultRates(detection_failure=0.5, action_failure=0.5))
    copy.load_data(data)
    assert copy.faults.counts == w.faults.counts
    assert [copy.faults.action_fails("x") for _ in range(20)] == [
        w.faults.action_fails("x") for _ in range(20)
    ]
