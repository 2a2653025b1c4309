"""OR precondition entries (rules (OR-1)–(OR-3) of `app.engine.links`) and graded
observations (`WorldState.degree`), on tiny networks worked out by hand.

As in test_maes.py: one `maes` iteration, normalisation off, φ = 10, γ = 20, δ = 30
(φ/γ = ½, δ/γ = 1.5). Every test runs on both backends (numpy, python).
"""

import random
from collections.abc import Mapping, Sequence
from typing import Any

import pytest

from app.engine.links import build_links
from app.engine.model import AnyOf, Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, Parameters, SpreadStep
from app.engine.spreading.maes import spread_maes
from app.engine.spreading.transfer import external_inputs
from app.engine.vocabulary import LinkType

PARAMS = Parameters(phi=10.0, gamma=20.0, delta=30.0, pi=20.0)
BACKENDS = pytest.mark.parametrize("backend", ["numpy", "python"])
ENV, PRE, SUC, CON = (
    LinkType.ENVIRONMENT,
    LinkType.PREDECESSOR,
    LinkType.SUCCESSOR,
    LinkType.CONFLICTOR,
)


def step(
    behaviours: Sequence[Behaviour],
    state: WorldState,
    goals: Sequence[Goal] = (),
    activation: Mapping[str, float] | None = None,
    **options: Any,
) -> SpreadStep:
    net = BehaviourNetwork(behaviours, goals, strategy="maes", params=PARAMS, options=options)
    view = net.view(state)
    return spread_maes(
        view, activation or {}, PARAMS, {"normalise": False, **options}, random.Random(0)
    )


# --- the entry itself -------------------------------------------------------------------


def test_behaviour_when_any_entry_then_executable_when_one_alternative_holds() -> None:
    door = Behaviour("Open", preconditions=(AnyOf(("Have Key", "Have Code")), "Near Door"))
    assert not door.is_executable(WorldState(["Near Door"]))
    assert door.is_executable(WorldState(["Near Door", "have code"]))
    assert door.is_executable(WorldState(["Near Door", "Have Key", "Have Code"]))
    assert not door.is_executable(WorldState(["Have Key"]))
    assert len(door.pre_entries) == 2
    assert door.precondition_data() == [{"any": ["Have Key", "Have Code"]}, "Near Door"]


def test_behaviour_when_entry_given_as_json_then_same_as_anyof() -> None:
    data = Behaviour("B", preconditions=({"any": ["p", "q"]}, "r"))  # type: ignore[arg-type]
    assert data == Behaviour("B", preconditions=(AnyOf(("p", "q")), "r"))


def test_behaviour_when_entry_implied_or_single_then_plain() -> None:
    # p ∧ (p ∨ q) = p; (r ∨ r) = r: no OR entry is left
    b = Behaviour("B", preconditions=("p", AnyOf(("p", "q")), AnyOf(("r", "R"))))
    assert b.pre_entries == (frozenset({"p"}), frozenset({"r"}))
    assert not b.alternatives


def test_behaviour_when_proposition_in_two_entries_then_error() -> None:
    with pytest.raises(ValueError, match="'q' appears in two precondition entries"):
        Behaviour("B", preconditions=(AnyOf(("p", "q")), AnyOf(("q", "r"))))


def test_links_when_entry_holds_then_no_predecessor_nor_successor_for_the_other() -> None:
    # A needs (k ∨ c); K adds k, C adds c. With c true A is executable: environment c → A,
    # no predecessor A → K (k false, but the entry holds), no successor K → A.
    a = Behaviour("A", preconditions=(AnyOf(("k", "c")),), add=("g",))
    k = Behaviour("K", add=("k",))
    c = Behaviour("C", add=("c",))
    links = build_links([a, k, c], [Goal("g")], WorldState(["c"]))
    kinds = {(link.type, link.source, link.target) for link in links}
    assert kinds == {(ENV, "c", "A"), (LinkType.GOAL, "g", "A")}
    unmet = build_links([a, k, c], [Goal("g")], WorldState())
    assert {(link.type, link.source, link.target) for link in unmet} == {
        (LinkType.GOAL, "g", "A"),
        (PRE, "A", "K"),
        (PRE, "A", "C"),
        (SUC, "K", "A"),
        (SUC, "C", "A"),
    }


# --- energies -------------------------------------------------------------------------


@BACKENDS
def test_spread_when_entry_unmet_then_backward_energy_divided_among_alternatives(
    backend: str,
) -> None:
    # A needs (k ∨ c), adds g (goal, false). K adds k, C adds c, both executable.
    # From α = {A: 8, K: 2, C: 4}:
    #   goal → A: γ/(N·M) = 20/(1·1) = 20
    #   successor K → A (OR-3): α(K)·(φ/γ)/(N·M) = 2·0.5/(1·1) = 1; C → A: 4·0.5 = 2
    #   A = 8 + 20 + 1 + 2 = 31
    #   predecessor A → K (OR-1): α(A)·1/(k(e)·#A(k)·#add(K)) = 8/(2·1·1) = 4; K = 2 + 4 = 6
    #   A → C likewise: C = 4 + 4 = 8
    a = Behaviour("A", preconditions=(AnyOf(("k", "c")),), add=("g",))
    k = Behaviour("K", add=("k",))
    c = Behaviour("C", add=("c",))
    result = step(
        [a, k, c], WorldState(), [Goal("g")], {"A": 8.0, "K": 2.0, "C": 4.0}, backend=backend
    )
    assert dict(result.activation) == pytest.approx({"A": 31.0, "K": 6.0, "C": 8.0})


@BACKENDS
def test_spread_when_plain_preconditions_then_no_division_by_alternatives(backend: str) -> None:
    # the same with A needing k and c (both): predecessor A → K = 8/(1·1·1) = 8, K = 10;
    # successor K → A = 2·0.5/(1·M = 2) = 0.5, C → A = 4·0.5/2 = 1; A = 8 + 20 + 1.5
    a = Behaviour("A", preconditions=("k", "c"), add=("g",))
    k = Behaviour("K", add=("k",))
    c = Behaviour("C", add=("c",))
    result = step(
        [a, k, c], WorldState(), [Goal("g")], {"A": 8.0, "K": 2.0, "C": 4.0}, backend=backend
    )
    assert dict(result.activation) == pytest.approx({"A": 29.5, "K": 10.0, "C": 12.0})


@BACKENDS
def test_spread_when_two_alternatives_true_then_environment_split_between_them(
    backend: str,
) -> None:
    # A needs (k ∨ c) and n; k, c, n true. M = #pre(A) = 2 entries; t(e) = 2 (OR-2):
    #   k → A: φ/(t·N(k)·M) = 10/(2·1·2) = 2.5; c → A: 2.5; n → A: 10/(1·1·2) = 5; A = 10,
    #   what A would get with its entry and n true as plain propositions (5 + 5).
    # With only k true: k → A = 10/(1·1·2) = 5, n → A = 5: A = 10 again.
    a = Behaviour("A", preconditions=(AnyOf(("k", "c")), "n"))
    both = step([a], WorldState(["k", "c", "n"]), backend=backend)
    one = step([a], WorldState(["k", "n"]), backend=backend)
    assert dict(both.activation) == pytest.approx({"A": 10.0})
    assert dict(one.activation) == pytest.approx({"A": 10.0})


@BACKENDS
def test_spread_when_two_alternatives_true_then_conflictor_inhibition_split(
    backend: str,
) -> None:
    # A needs (k ∨ c), k and c true; B deletes k. From α = {A: 6, B: 10}, "plain" rule:
    #   conflictor A → B for k (OR-2): α(A)·(δ/γ)/(t·N·#del(B)) = 6·1.5/(2·1·1) = 4.5
    #   environment k → A: 10/(2·1·1) = 5, c → A: 5; A = 6 + 10 = 16; B = 10 − 4.5 = 5.5
    # With c false (t = 1): inhibition 6·1.5/1 = 9, B = 1; A = 6 + 10 (k → A alone) = 16
    a = Behaviour("A", preconditions=(AnyOf(("k", "c")),))
    b = Behaviour("B", delete=("k",))
    start = {"A": 6.0, "B": 10.0}
    both = step(
        [a, b], WorldState(["k", "c"]), activation=start, conflict_rule="plain", backend=backend
    )
    one = step([a, b], WorldState(["k"]), activation=start, conflict_rule="plain", backend=backend)
    assert dict(both.activation) == pytest.approx({"A": 16.0, "B": 5.5})
    assert dict(one.activation) == pytest.approx({"A": 16.0, "B": 1.0})


# --- graded observations --------------------------------------------------------------


@BACKENDS
def test_spread_when_proposition_partly_true_then_environment_input_times_degree(
    backend: str,
) -> None:
    # A needs n (degree 0.25) and f (true); M = 2. n → A: φ·d/(N·M) = 10·0.25/(1·2) = 1.25,
    # f → A: 10/(1·2) = 5; A = 6.25. A is not executable (n is not true), and it still
    # spreads backward to G, which adds n: 6.25 → α(A) = 0 at the start, so G gets 0.
    a = Behaviour("A", preconditions=("n", "f"))
    g = Behaviour("G", add=("n",))
    state = WorldState(["f"], {"n": 0.25})
    result = step([a, g], state, backend=backend)
    assert dict(result.activation) == pytest.approx({"A": 6.25, "G": 0.0})
    net = BehaviourNetwork([a, g], [], strategy="maes", options={"backend": backend})
    assert net.view(state).executable == frozenset({"G"})
    assert (PRE, "A", "G") in {(x.type, x.source, x.target) for x in net.view(state).links}


@BACKENDS
def test_spread_when_degrees_zero_or_one_then_binary_network(backend: str) -> None:
    # degree 1 is a true proposition and degree 0 a false one: the same state exactly.
    a = Behaviour("A", preconditions=("n", "f"), add=("g",))
    g = Behaviour("G", add=("n",))
    graded = WorldState(["f"], {"n": 0.0})
    assert graded == WorldState(["f"])
    start = {"A": 3.0, "G": 1.0}
    assert dict(step([a, g], graded, [Goal("g")], start, backend=backend).activation) == (
        pytest.approx(dict(step([a, g], WorldState(["f"]), [Goal("g")], start).activation))
    )
    with pytest.raises(ValueError, match="must be < 1"):
        WorldState([], {"n": 1.0})


def test_transfer_inputs_when_partly_true_then_phi_times_degree_over_n() -> None:
    # packets / sequential, eq. (7) without M: n (0.5) is needed by A and B (N = 2):
    # φ·d/N = 10·0.5/2 = 2.5 each; f true, needed by A only: 10.
    a = Behaviour("A", preconditions=("n", "f"))
    b = Behaviour("B", preconditions=("n",))
    net = BehaviourNetwork([a, b], [], strategy="packets", params=PARAMS)
    inputs = external_inputs(net.view(WorldState(["f"], {"n": 0.5})), PARAMS, {})
    amounts = {(s, t): x for parts in inputs.values() for _k, s, t, x in parts}
    assert amounts == pytest.approx({("n", "A"): 2.5, ("n", "B"): 2.5, ("f", "A"): 10.0})


def test_transfer_inputs_when_two_alternatives_true_then_split_by_t() -> None:
    # A needs (k ∨ c), both true: φ/(t·N) = 10/(2·1) = 5 from each
    a = Behaviour("A", preconditions=(AnyOf(("k", "c")),))
    net = BehaviourNetwork([a], [], strategy="packets", params=PARAMS)
    inputs = external_inputs(net.view(WorldState(["k", "c"])), PARAMS, {})
    amounts = {(s, t): x for parts in inputs.values() for _k, s, t, x in parts}
    assert amounts == pytest.approx({("k", "A"): 5.0, ("c", "A"): 5.0})
