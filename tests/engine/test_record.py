"""The decision record (`app.engine.record`): parts that add up to the energy, the
runner-up, the margin and the reason, by hand on tiny networks and on random ones."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, Parameters
from app.engine.record import PART_NAMES, Reason

NAMES = ["p", "q", "r", "s", "t"]


def parts_of(decision: Any, name: str) -> dict[str, float]:
    record = decision.record
    return next(b.parts for b in record.behaviours if b.name == name)


def test_record_when_one_behaviour_normalised_then_goal_and_environment_keep_their_shares() -> None:
    # A needs x (true) and adds the goal g: γ = 70 and φ = 20 arrive each iteration and A
    # alone is normalised to π = 20, so the account is scaled by 20/90 in iteration 1 and
    # by 20/110 afterwards: goal 70/90·20 = 140/9, environment 20/90·20 = 40/9 throughout.
    net = BehaviourNetwork(
        [Behaviour("A", preconditions=("x",), add=("g",))], [Goal("g")], strategy="maes"
    )
    decision = net.decide(WorldState(["x"]), record=True)
    record = decision.record
    assert record is not None
    assert (record.selected, record.reason, record.iterations) == ("A", Reason.ONLY_EXECUTABLE, 9)
    assert record.threshold == pytest.approx(45 * 0.9**8)
    assert record.runner_up is None and record.margin is None
    parts = parts_of(decision, "A")
    assert parts["goal"] == pytest.approx(140 / 9)
    assert parts["environment"] == pytest.approx(40 / 9)
    assert sum(parts.values()) == pytest.approx(20.0, abs=1e-12)
    assert [len(s.energies) for s in record.steps] == [1] * 9
    assert [s.selected for s in record.steps] == [None] * 8 + ["A"]


@pytest.mark.parametrize("backend", ["numpy", "python"])
def test_record_when_two_iterations_of_maes_then_parts_by_hand(backend: str) -> None:
    # A (needs x, true; adds y) and B (needs y; adds g), goal g, Maes 1989's φ 20, γ 70,
    # π 20, θ 16. Iteration 1: A gets φ = 20 from x, B γ = 70 from g; normalised by
    # 40/90: A 80/9 (environment), B 280/9 (goal); θ 16 not reached.
    # Iteration 2: A += 20 (x) + 280/9 (predecessor from B, α(B)/(1·1)) = 60;
    # B += 70 (g) + 80/9·(20/70) = 160/63 (successor from A) = 6530/63; the total 10310/63
    # is normalised to 40, so every part is scaled by s = 252/1031; A = 15120/1031 ≈ 14.67
    # reaches θ·0.9 = 14.4.
    net = BehaviourNetwork(
        [
            Behaviour("A", preconditions=("x",), add=("y",)),
            Behaviour("B", preconditions=("y",), add=("g",)),
        ],
        [Goal("g")],
        strategy="maes",
        params=Parameters(theta=16.0),
        options={"backend": backend},
    )
    decision = net.decide(WorldState(["x"]), record=True)
    record = decision.record
    assert record is not None
    assert (record.selected, record.iterations, record.reason) == ("A", 2, Reason.ONLY_EXECUTABLE)
    s = 252 / 1031
    a, b = parts_of(decision, "A"), parts_of(decision, "B")
    assert a["environment"] == pytest.approx((80 / 9 + 20) * s)
    assert a["predecessor"] == pytest.approx(280 / 9 * s)
    assert b["goal"] == pytest.approx((280 / 9 + 70) * s)
    assert b["successor"] == pytest.approx(160 / 63 * s)
    assert decision.energies["A"] == pytest.approx(15120 / 1031)
    for name in ("A", "B"):
        assert sum(parts_of(decision, name).values()) == pytest.approx(
            decision.energies[name], abs=1e-12
        )
    assert record.steps[0].energies == pytest.approx({"A": 80 / 9, "B": 280 / 9})
    assert [s.threshold for s in record.steps] == pytest.approx([16.0, 14.4])


def test_record_when_carried_over_then_it_is_scaled_like_every_part() -> None:
    # A starts with 10 carried over; with normalisation off, 20 (x) and 70 (g) add to it.
    net = BehaviourNetwork(
        [Behaviour("A", preconditions=("x",), add=("g",))],
        [Goal("g")],
        strategy="maes",
        options={"normalise": False},
    )
    net.activation = {"A": 10.0}
    decision = net.decide(WorldState(["x"]), record=True)
    parts = parts_of(decision, "A")
    assert (parts["carried_over"], parts["environment"], parts["goal"]) == (10.0, 20.0, 70.0)
    assert decision.energies["A"] == 100.0


def two_goals(second: float, **kwargs: Any) -> BehaviourNetwork:
    return BehaviourNetwork(
        [
            Behaviour("A", preconditions=("x",), add=("g1",)),
            Behaviour("C", preconditions=("x",), add=("g2",)),
        ],
        [Goal("g1"), Goal("g2", motivation=second)],
        strategy="maes",
        params=Parameters(theta=5.0),
        **kwargs,
    )


def test_record_when_equal_energies_then_tie_broken_by_declaration_order() -> None:
    record = two_goals(1.0).decide(WorldState(["x"]), record=True).record
    assert record is not None
    assert (record.selected, record.runner_up, record.reason) == ("A", "C", Reason.TIE_BREAK)
    assert record.margin == pytest.approx(0.0, abs=1e-12)


def test_record_when_one_goal_wanted_more_then_most_energy_and_margin() -> None:
    # Inputs: φ/N = 20/2 from x (shared by A and C) and γ·m: A 10 + 70 = 80, C 10 + 35 = 45;
    # normalised to a total of 2π = 40 (×40/125): A 25.6, C 14.4, margin 11.2.
    record = two_goals(0.5).decide(WorldState(["x"]), record=True).record
    assert record is not None
    assert (record.selected, record.runner_up, record.reason) == ("A", "C", Reason.MOST_ENERGY)
    assert record.margin == pytest.approx(11.2)


def test_record_when_committed_behaviour_wins_against_more_energy_then_commitment() -> None:
    net = two_goals(0.5, options={"commitment": 1.0})
    decision = net.decide(WorldState(["x"]), committed=["C"], record=True)
    record = decision.record
    assert record is not None
    assert (record.selected, record.runner_up, record.reason) == ("C", "A", Reason.COMMITMENT)
    bonus = 25.6  # κ · max |a| over the executable behaviours (A's 25.6), κ = 1
    by_name = {b.name: b for b in record.behaviours}
    assert by_name["C"].bonus == pytest.approx(bonus) and by_name["A"].bonus == 0.0
    assert record.margin == pytest.approx(14.4 + bonus - 25.6)


def test_record_when_nothing_executable_then_reason_none() -> None:
    net = BehaviourNetwork(
        [Behaviour("A", preconditions=("x",), add=("g",))],
        [Goal("g")],
        strategy="maes",
        params=Parameters(max_iterations=3),
    )
    record = net.decide(WorldState(), record=True).record
    assert record is not None
    assert (record.selected, record.reason, record.iterations) == (None, Reason.NONE, 3)


def test_decide_when_record_not_asked_then_none_kept() -> None:
    assert two_goals(1.0).decide(WorldState(["x"])).record is None


@st.composite
def networks(draw: st.DrawFn) -> tuple[list[Behaviour], list[Goal], list[WorldState]]:
    count = draw(st.integers(min_value=1, max_value=6))
    behaviours = [
        Behaviour(
            f"B{i}",
            preconditions=tuple(draw(st.lists(st.sampled_from(NAMES), max_size=3, unique=True))),
            add=tuple(draw(st.lists(st.sampled_from(NAMES), max_size=3, unique=True))),
            delete=tuple(draw(st.lists(st.sampled_from(NAMES), max_size=2, unique=True))),
        )
        for i in range(count)
    ]
    goals = [
        Goal(f"G{i}", draw(st.sampled_from(NAMES)), motivation=draw(st.sampled_from([0.5, 1.0])))
        for i in range(draw(st.integers(min_value=0, max_value=3)))
    ]
    states = [
        WorldState(draw(st.lists(st.sampled_from(NAMES), max_size=5)))
        for _ in range(draw(st.integers(min_value=1, max_value=4)))
    ]
    return behaviours, goals, states


STRATEGIES = [
    ("maes", {"backend": "numpy"}),
    ("maes", {"backend": "python"}),
    ("maes", {"backend": "numpy", "negative_activation": "clamp", "conflict_rule": "plain"}),
    ("maes", {"backend": "python", "normalise": False}),
    ("tyrrell", {"backend": "numpy"}),
    ("tyrrell", {"backend": "python"}),
    ("goal_division", {"backend": "numpy"}),
    ("goal_division", {"backend": "python"}),
    ("sequential", {}),
    ("sequential", {"firing": "random"}),
    ("packets", {}),
    ("packets", {"merge": True, "link_order": ["successor", "predecessor", "conflictor"]}),
]


@settings(max_examples=300, deadline=None)
@given(data=st.data(), network=networks())
def test_record_when_random_network_then_parts_sum_to_energy_for_every_strategy(
    data: st.DataObject, network: tuple[list[Behaviour], list[Goal], list[WorldState]]
) -> None:
    behaviours, goals, states = network
    strategy, options = data.draw(st.sampled_from(STRATEGIES))
    options = {
        **options,
        "reset": data.draw(st.sampled_from(["zero", "all", "mean", "none"])),
        "commitment": data.draw(st.sampled_from([0.0, 1.0])),
    }
    params = Parameters(
        theta=data.draw(st.sampled_from([5.0, 45.0])),
        max_iterations=data.draw(st.integers(min_value=1, max_value=6)),
    )
    recorded = BehaviourNetwork(
        behaviours, goals, strategy=strategy, params=params, options=options
    )
    plain = BehaviourNetwork(behaviours, goals, strategy=strategy, params=params, options=options)
    committed = [behaviours[-1].name]
    for state in states:
        decision = recorded.decide(state, committed=committed, record=True)
        same = plain.decide(state, committed=committed)
        assert (decision.selected, decision.energies) == (same.selected, same.energies)
        record = decision.record
        assert record is not None
        assert [b.name for b in record.behaviours] == [b.name for b in behaviours]
        for entry in record.behaviours:
            assert list(entry.parts) == list(PART_NAMES)
            assert entry.energy == decision.energies[entry.name]
            assert entry.executable == (entry.name in decision.executable)
            total = sum(entry.parts.values())
            assert abs(total - entry.energy) <= 1e-9 * max(1.0, abs(entry.energy)), entry
        assert record.selected == decision.selected
        assert record.iterations == decision.iterations == len(record.steps)
        assert record.threshold == decision.threshold
        if record.selected is None:
            assert record.reason is Reason.NONE
        elif len([b for b in record.behaviours if b.executable]) == 1:
            assert record.reason is Reason.ONLY_EXECUTABLE
        else:
            assert record.runner_up not in (None, record.selected)
            assert record.margin is not None
            if record.reason is not Reason.COMMITMENT:
                assert record.margin >= -1e-9
