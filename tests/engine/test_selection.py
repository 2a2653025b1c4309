"""Action selection (§2.2.4.2.3), the threshold mechanics and the reset policies (§2.2.4.5).

The threshold tests drive `BehaviourNetwork.decide` with a scripted spreader that returns
fixed activations, so the numbers are the threshold's alone.
"""

import random
from collections.abc import Mapping, Sequence
from typing import Any

import pytest

from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, NetworkView, Parameters, SpreadStep
from app.engine.selection import apply_reset, commitment_bonus, select
from app.engine.vocabulary import ResetPolicy


def view(names: str, executable: Sequence[str]) -> NetworkView:
    behaviours = [Behaviour(n) for n in names.split()]
    return NetworkView.build(behaviours, [], WorldState(), (), executable=executable)


def test_select_when_several_executable_above_threshold_then_highest() -> None:
    v = view("A B C", ["A", "B", "C"])
    assert select(v, {"A": 50.0, "B": 70.0, "C": 60.0}, 45.0) == "B"


def test_select_when_highest_not_executable_then_next_executable() -> None:
    v = view("A B", ["A"])
    assert select(v, {"A": 50.0, "B": 90.0}, 45.0) == "A"


def test_select_when_all_below_threshold_then_none() -> None:
    v = view("A B", ["A", "B"])
    assert select(v, {"A": 44.9, "B": 10.0}, 45.0) is None


def test_select_when_exactly_at_threshold_then_selected() -> None:
    assert select(view("A", ["A"]), {"A": 45.0}, 45.0) == "A"


def test_select_when_tie_then_first_declared_wins() -> None:
    v = view("A B C", ["A", "B", "C"])
    assert select(v, {"A": 10.0, "B": 60.0, "C": 60.0}, 45.0) == "B"
    assert select(v, {"A": 10.0, "B": 60.0, "C": 60.0 + 1e-12}, 45.0) == "B"  # within 1e-9
    assert select(v, {"A": 10.0, "B": 60.0, "C": 60.0 + 1e-6}, 45.0) == "C"


def test_select_when_behaviour_missing_from_activation_then_energy_zero() -> None:
    assert select(view("A", ["A"]), {}, 0.0) == "A"
    assert select(view("A", ["A"]), {}, 1.0) is None


class Scripted:
    """A spreader that returns the given activations, one per iteration (the last repeats)."""

    def __init__(self, *activations: Mapping[str, float]) -> None:
        self.activations = list(activations)
        self.calls = 0

    def __call__(
        self,
        view: NetworkView,
        activation: Mapping[str, float],
        params: Parameters,
        options: Mapping[str, Any],
        rng: random.Random,
    ) -> SpreadStep:
        self.calls += 1
        return SpreadStep(
            activation=dict(self.activations[min(self.calls, len(self.activations)) - 1])
        )


def scripted_network(
    monkeypatch: pytest.MonkeyPatch,
    spreader: Scripted,
    params: Parameters | None = None,
    **options: Any,
) -> BehaviourNetwork:
    net = BehaviourNetwork(
        [Behaviour("A"), Behaviour("B"), Behaviour("C", preconditions=("never",))],
        [],
        params=params or Parameters(),
        options=options,
    )
    monkeypatch.setattr(net, "_spread", spreader)
    return net


def test_decide_when_nothing_selectable_then_threshold_lowered_ten_percent_until_it_is(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # a(A) = 30 every iteration: θ = 45, 40.5, 36.45, 32.805, 29.5245 → selected at the 5th.
    # C has more energy but is not executable.
    net = scripted_network(monkeypatch, Scripted({"A": 30.0, "B": 20.0, "C": 99.0}))
    decision = net.decide(WorldState())
    assert decision.selected == "A"
    assert decision.iterations == 5
    assert decision.threshold == pytest.approx(45 * 0.9**4)  # 29.5245


def test_decide_when_threshold_decay_set_then_lowered_by_that_fraction(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # decay ½: θ = 45, 22.5 → a(A) = 30 is selected at the 2nd iteration
    params = Parameters(threshold_decay=0.5)
    net = scripted_network(monkeypatch, Scripted({"A": 30.0}), params)
    decision = net.decide(WorldState())
    assert (decision.selected, decision.iterations, decision.threshold) == ("A", 2, 22.5)


def test_decide_when_max_iterations_reached_then_nothing_selected(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # 45·0.9² = 36.45 > 30 after 3 iterations; the decision reports the last θ compared
    spreader = Scripted({"A": 30.0})
    net = scripted_network(monkeypatch, spreader, Parameters(max_iterations=3))
    decision = net.decide(WorldState())
    assert (decision.selected, decision.iterations, spreader.calls) == (None, 3, 3)
    assert decision.threshold == pytest.approx(36.45)
    assert decision.contributions == ()


def test_decide_when_decided_again_then_threshold_starts_from_theta_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Maes 1989: θ is reset to its initial value whenever a module becomes active
    net = scripted_network(monkeypatch, Scripted({"A": 30.0}), reset="none")
    first, second = net.decide(WorldState()), net.decide(WorldState())
    assert (first.iterations, second.iterations) == (5, 5)


def test_decide_when_selected_then_energies_reported_before_reset(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    net = scripted_network(monkeypatch, Scripted({"A": 50.0, "B": 10.0}))
    decision = net.decide(WorldState())
    assert decision.energies == {"A": 50.0, "B": 10.0, "C": 0.0}
    assert net.activation == {"A": 0.0, "B": 10.0}  # reset "zero", the default


@pytest.mark.parametrize(
    ("policy", "after"),
    [
        (ResetPolicy.ZERO, {"A": 0.0, "B": 10.0, "C": 20.0}),
        (ResetPolicy.ALL, {"A": 0.0, "B": 0.0, "C": 0.0}),
        (ResetPolicy.MEAN, {"A": 20.0, "B": 10.0, "C": 20.0}),  # (30 + 10 + 20)/3 = 20
        (ResetPolicy.NONE, {"A": 30.0, "B": 10.0, "C": 20.0}),
    ],
)
def test_apply_reset_when_policy_then_activation_after_selection(
    policy: ResetPolicy, after: dict[str, float]
) -> None:
    before = {"A": 30.0, "B": 10.0, "C": 20.0}
    assert apply_reset(policy, before, "A") == after
    assert before == {"A": 30.0, "B": 10.0, "C": 20.0}  # a new mapping; input unchanged


@pytest.mark.parametrize(
    ("reset", "after"),
    [
        ("zero", {"A": 0.0, "B": 12.0}),
        ("all", {"A": 0.0, "B": 0.0}),
        ("mean", {"A": 30.0, "B": 12.0}),
    ],
)
def test_decide_when_reset_option_then_policy_applied_after_selection(
    monkeypatch: pytest.MonkeyPatch, reset: str, after: dict[str, float]
) -> None:
    # mean: a(A) = (48 + 12)/2 = 30
    net = scripted_network(monkeypatch, Scripted({"A": 48.0, "B": 12.0}), reset=reset)
    assert net.decide(WorldState()).selected == "A"
    assert net.activation == after


def test_commitment_bonus_when_committed_executable_then_kappa_times_largest_energy() -> None:
    # κ = 0.5, largest |a| over executable A, B is |−40| = 40 → bonus 20
    v = view("A B C", ["A", "B"])
    activation = {"A": 10.0, "B": -40.0, "C": 90.0}
    assert commitment_bonus(v, activation, ["A"], 0.5) == 20.0
    assert commitment_bonus(v, activation, ["C"], 0.5) == 0.0  # C not executable
    assert commitment_bonus(v, activation, ["A"], 0.0) == 0.0


def test_select_when_committed_with_bonus_then_it_competes_with_the_bonus() -> None:
    # B: 50 > A: 35, but committed A competes with 35 + 20 = 55
    v = view("A B", ["A", "B"])
    assert select(v, {"A": 35.0, "B": 50.0}, 45.0, committed=["A"], bonus=20.0) == "A"
    assert select(v, {"A": 35.0, "B": 60.0}, 45.0, committed=["A"], bonus=20.0) == "B"


def test_select_when_committed_energy_negative_then_it_competes_from_zero() -> None:
    # B: 27.4; committed A: a = −2.4, so ã = max(−2.4, 0) + 27.4 · κ(1) = 27.4: a tie with B,
    # which goes to the committed A although B is declared first
    v = view("B A", ["A", "B"])
    activation = {"A": -2.4, "B": 27.4}
    bonus = commitment_bonus(v, activation, ["A"], 1.0)
    assert bonus == 27.4
    assert select(v, activation, 10.0, committed=["A"], bonus=bonus) == "A"
    # κ = 0.5: ã(A) = 0 + 13.7 < 27.4, B still takes over
    assert select(v, activation, 10.0, committed=["A"], bonus=13.7) == "B"
    # without the floor A would have had −2.4 + 27.4 = 25.0 and lost; below θ it is out
    assert select(v, activation, 30.0, committed=["A"], bonus=bonus) is None


@pytest.mark.parametrize("backend", ["numpy", "python"])
def test_decide_when_committed_inhibited_then_selected_and_record_bonus_is_what_lifted_it(
    backend: str,
) -> None:
    # Pick up X needs Hand Empty, which it deletes: Go to Y (which needs Hand Empty too)
    # takes energy from it through the conflictor link, so it arrives below 0 when committed
    go_y = Behaviour("Go to Y", ["Y Found", "Hand Empty"], ["Near Y"])
    pick = Behaviour("Pick up X", ["Near X", "Hand Empty"], ["Have X"], ["Hand Empty"])
    use = Behaviour("Use X", ["Have X", "Near Y"], ["Done"])
    net = BehaviourNetwork(
        [go_y, pick, use],
        [Goal("G", "Done", 1.0)],
        options={"commitment": 1.0, "backend": backend},
        params=Parameters(theta=5.0),
    )
    state = WorldState(["Y Found", "Hand Empty", "Near X"])
    net.activation = {"Go to Y": 20.0, "Pick up X": -30.0}  # carried over from earlier ticks
    decision = net.decide(state, committed=["Pick up X"], record=True)
    energies = decision.energies
    assert energies["Pick up X"] < 0 < energies["Go to Y"]
    assert decision.selected == "Pick up X"
    assert decision.record is not None
    [lifted] = [b for b in decision.record.behaviours if b.bonus]
    assert lifted.name == "Pick up X"
    # what it competed with: max(a, 0) + κ · max|a| over the executable = max|a|
    largest = max(abs(energies["Go to Y"]), abs(energies["Pick up X"]))
    assert lifted.energy + lifted.bonus == pytest.approx(largest)
    assert decision.record.reason.value == "commitment"
