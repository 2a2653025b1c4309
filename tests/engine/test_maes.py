"""The `maes` strategy (§2.2.4.2.3–2.2.4.2.4, eq. (1); Maes 1989) on 2–4 behaviour networks.

Every expected number is worked out by hand in the test. Unless a test says otherwise
normalisation is off, so the raw formulas show: φ = 10, γ = 20, δ = 30 (φ/γ = ½,
δ/γ = 1.5).
"""

import random
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.engine.links import acyclic_goal_counts, build_links, goals_by_behaviour
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, NetworkView, Parameters, SpreadStep
from app.engine.spreading.maes import (
    GOAL_DIVISION_RULE,
    MAES_RULE,
    TYRRELL_RULE,
    DivisionRule,
    division_rule,
    m_factor,
    spread_maes,
    spread_with_rule,
)
from app.engine.vocabulary import Division, GoalCount, LinkType

PARAMS = Parameters(phi=10.0, gamma=20.0, delta=30.0, pi=20.0)
RAW = {"normalise": False}
ENV, GOAL, PROT = LinkType.ENVIRONMENT, LinkType.GOAL, LinkType.PROTECTED_GOAL
PRE, SUC, CON = LinkType.PREDECESSOR, LinkType.SUCCESSOR, LinkType.CONFLICTOR


def step(
    behaviours: Sequence[Behaviour],
    state: Sequence[str] = (),
    goals: Sequence[Goal] = (),
    activation: Mapping[str, float] | None = None,
    params: Parameters = PARAMS,
    **options: Any,
) -> SpreadStep:
    """One `maes` iteration, through the network's own view (links from propositions)."""
    net = BehaviourNetwork(behaviours, goals, strategy="maes", params=params)
    view = net.view(WorldState(state))
    return spread_maes(view, activation or {}, params, {**RAW, **options}, random.Random(0))


def test_spread_maes_when_state_input_then_phi_divided_by_n_and_m() -> None:
    # x true; A needs x, y; B needs x. N(x) = 2 behaviours share x.
    # A: φ/(N·M) = 10/(2·2) = 2.5;  B: 10/(2·1) = 5
    a = Behaviour("A", preconditions=("x", "y"))
    b = Behaviour("B", preconditions=("x",))
    assert step([a, b], ["x"]).activation == pytest.approx({"A": 2.5, "B": 5.0})


def test_spread_maes_when_environment_weights_then_state_input_scaled_per_behaviour() -> None:
    # the first test's 2.5 and 5 with w(A) = 0.4 and w(B) left at 1: A = 1, B = 5
    a = Behaviour("A", preconditions=("x", "y"))
    b = Behaviour("B", preconditions=("x",))
    result = step([a, b], ["x"], environment_weights={"A": 0.4})
    assert result.activation == pytest.approx({"A": 1.0, "B": 5.0})


def test_spread_maes_when_goal_input_then_gamma_times_motivation_divided_by_n_and_m() -> None:
    # goal g (motivation 0.5) false; A adds g, h; B adds g. N(g) = 2.
    # A: γ·m/(N·M) = 20·0.5/(2·2) = 2.5;  B: 20·0.5/(2·1) = 5
    a = Behaviour("A", add=("g", "h"))
    b = Behaviour("B", add=("g",))
    result = step([a, b], goals=[Goal("g", motivation=0.5)])
    assert result.activation == pytest.approx({"A": 2.5, "B": 5.0})


def test_spread_maes_when_protected_goal_then_delta_taken_away_divided_by_n_and_m() -> None:
    # goal g true; A deletes g, k; B deletes g. N(g) = 2.
    # A: −δ/(N·M) = −30/(2·2) = −7.5;  B: −30/(2·1) = −15
    a = Behaviour("A", delete=("g", "k"))
    b = Behaviour("B", delete=("g",))
    assert step([a, b], ["g"], [Goal("g")]).activation == pytest.approx({"A": -7.5, "B": -15.0})


def test_spread_maes_when_backward_spreading_then_divided_by_achievers_and_add_list() -> None:
    # A needs p (false), α(A) = 40; B adds p, q; C adds p: N = 2 achievers.
    # B: α(A)/(N·M) = 40/(2·2) = 10;  C: 40/(2·1) = 20.
    # B and C are executable and spread forward to A (successor B → A, C → A), but from
    # their previous activation, 0 (synchronous update): A stays 40.
    a = Behaviour("A", preconditions=("p",))
    b = Behaviour("B", add=("p", "q"))
    c = Behaviour("C", add=("p",))
    result = step([a, b, c], activation={"A": 40.0})
    assert result.activation == pytest.approx({"A": 40.0, "B": 10.0, "C": 20.0})


def test_spread_maes_when_forward_spreading_then_phi_over_gamma_divided_by_needers_and_pre() -> (
    None
):
    # A executable, α(A) = 32, adds p (false); B needs p, r; C needs p: N = 2 needers.
    # B: α·(φ/γ)/(N·M) = 32·½/(2·2) = 4;  C: 32·½/(2·1) = 8.
    a = Behaviour("A", add=("p",))
    b = Behaviour("B", preconditions=("p", "r"))
    c = Behaviour("C", preconditions=("p",))
    result = step([a, b, c], activation={"A": 32.0})
    assert result.activation == pytest.approx({"A": 32.0, "B": 4.0, "C": 8.0})


def test_spread_maes_when_forward_spreading_from_non_executable_then_nothing_moves() -> None:
    # A needs z (false), so it is not executable: no successor link A → B.
    a = Behaviour("A", preconditions=("z",), add=("p",))
    b = Behaviour("B", preconditions=("p",))
    assert step([a, b], activation={"A": 32.0}).activation == pytest.approx({"A": 32.0, "B": 0.0})


# Conflicts: A needs x (true), B deletes x. φ = 10 gives A its environment input 10.
CONFLICT = [Behaviour("A", preconditions=("x",)), Behaviour("B", delete=("x",))]


def test_spread_maes_when_conflictor_weaker_than_inhibition_then_not_below_zero() -> None:
    # A takes away α(A)·(δ/γ)/(N·M) = 40·1.5/(1·1) = 60 from B, limited to α(B) = 30
    # (Maes 1989): B = 30 − 30 = 0. A = 40 + φ/(1·1) = 50.
    result = step(CONFLICT, ["x"], activation={"A": 40.0, "B": 30.0})
    assert result.activation == pytest.approx({"A": 50.0, "B": 0.0})


def test_spread_maes_when_plain_conflict_rule_then_full_amount_taken() -> None:
    # the same, without Maes' limit: B = 30 − 60 = −30
    result = step(CONFLICT, ["x"], activation={"A": 40.0, "B": 30.0}, conflict_rule="plain")
    assert result.activation == pytest.approx({"A": 50.0, "B": -30.0})


def test_spread_maes_when_source_activation_negative_then_conflictor_takes_nothing() -> None:
    result = step(CONFLICT, ["x"], activation={"A": -10.0, "B": 30.0})
    assert result.activation == pytest.approx({"A": 0.0, "B": 30.0})  # A: −10 + 10


# Mutual conflict: A needs x, deletes y; B needs y, deletes x; x, y true. φ = 0 hides the
# environment input; δ/γ = 10/20 = ½.
MUTUAL = [
    Behaviour("A", preconditions=("x",), delete=("y",)),
    Behaviour("B", preconditions=("y",), delete=("x",)),
]
MUTUAL_PARAMS = Parameters(phi=0.0, gamma=20.0, delta=10.0)


def test_spread_maes_when_mutual_conflictors_then_only_the_stronger_inhibits() -> None:
    # α(A) = 40 > α(B) = 30: A takes min(40·½/(1·1), 30) = 20 from B; B takes nothing.
    result = step(MUTUAL, ["x", "y"], activation={"A": 40.0, "B": 30.0}, params=MUTUAL_PARAMS)
    assert result.activation == pytest.approx({"A": 40.0, "B": 10.0})


def test_spread_maes_when_mutual_conflictors_equal_then_neither_inhibits() -> None:
    result = step(MUTUAL, ["x", "y"], activation={"A": 30.0, "B": 30.0}, params=MUTUAL_PARAMS)
    assert result.activation == pytest.approx({"A": 30.0, "B": 30.0})


def test_spread_maes_when_mutual_conflictors_and_plain_rule_then_both_inhibit() -> None:
    # A: 40 − 30·½ = 25;  B: 30 − 40·½ = 10
    result = step(
        MUTUAL,
        ["x", "y"],
        activation={"A": 40.0, "B": 30.0},
        params=MUTUAL_PARAMS,
        conflict_rule="plain",
    )
    assert result.activation == pytest.approx({"A": 25.0, "B": 10.0})


def test_spread_maes_when_two_propositions_join_one_pair_then_limit_applies_to_their_sum() -> None:
    # A needs x, w (true); B deletes x, w: two conflictor links A → B. N = 1, M = #del(B) = 2:
    # each takes 40·1.5/(1·2) = 30, together 60, limited to α(B) = 50 → B = 0.
    # A: 40 + 2·φ/(1·2) = 50.
    a = Behaviour("A", preconditions=("x", "w"))
    b = Behaviour("B", delete=("x", "w"))
    result = step([a, b], ["x", "w"], activation={"A": 40.0, "B": 50.0})
    assert result.activation == pytest.approx({"A": 50.0, "B": 0.0})


def test_spread_maes_when_normalising_then_mean_activation_is_pi() -> None:
    # raw 2.5 and 5 (first test) scaled by π·n/Σ = 20·2/7.5: A = 13.33…, B = 26.66…
    a = Behaviour("A", preconditions=("x", "y"))
    b = Behaviour("B", preconditions=("x",))
    result = step([a, b], ["x"], normalise=True)
    assert result.activation == pytest.approx({"A": 2.5 * 40 / 7.5, "B": 5.0 * 40 / 7.5})


def test_spread_maes_when_total_not_positive_then_normalisation_skipped() -> None:
    a = Behaviour("A", delete=("g", "k"))
    b = Behaviour("B", delete=("g",))
    result = step([a, b], ["g"], [Goal("g")], normalise=True)
    assert result.activation == pytest.approx({"A": -7.5, "B": -15.0})


def test_spread_maes_when_stale_names_in_activation_then_dropped() -> None:
    result = step([Behaviour("A")], activation={"A": 1.0, "Gone": 5.0})
    assert result.activation == {"A": 1.0}


def test_spread_maes_when_contributions_asked_then_they_name_the_links_and_amounts() -> None:
    # the backward-spreading network: B got 10 along predecessor A → B; C got 20.
    a = Behaviour("A", preconditions=("p",))
    b = Behaviour("B", add=("p", "q"))
    c = Behaviour("C", add=("p",))
    result = step([a, b, c], activation={"A": 40.0, "B": 8.0})
    assert dict(result.contributions["B"]) == pytest.approx({(PRE, "A"): 10.0})
    assert dict(result.contributions["C"]) == pytest.approx({(PRE, "A"): 20.0})
    # A got B's forward energy, 8·½/(1·1) = 4 (N = 1 needer of p), and C's, 0.
    assert dict(result.contributions["A"]) == pytest.approx({(SUC, "B"): 4.0, (SUC, "C"): 0.0})
    assert set(result.contributions) == {"A", "B", "C"}


def test_decide_when_maes_then_decision_explains_itself_with_its_links() -> None:
    # A needs x (true) and adds the goal g: goal input γ = 70 and environment input φ = 20
    # each iteration (Maes 1989 defaults). Alone in the network, A is normalised to π = 20
    # every iteration, below θ = 45, so the threshold drops by 10 % per fruitless
    # iteration until 45·0.9^8 = 19.37 ≤ 20: selected at iteration 9, after 9·70 = 630
    # from the goal and 9·20 = 180 from the environment.
    net = BehaviourNetwork(
        [Behaviour("A", preconditions=("x",), add=("g",))], [Goal("g")], strategy="maes"
    )
    decision = net.decide(WorldState(["x"]))
    assert decision.selected == "A"
    assert decision.iterations == 9
    assert decision.threshold == pytest.approx(45 * 0.9**8)
    assert decision.energies == pytest.approx({"A": 20.0})
    assert [(c.type, c.source) for c in decision.contributions] == [(GOAL, "g"), (ENV, "x")]
    assert [c.amount for c in decision.contributions] == pytest.approx([630.0, 180.0])
    assert net.activation == {"A": 0.0}  # reset to 0 after selection (Maes)


def test_spread_maes_when_gamma_zero_and_links_between_behaviours_then_rejected() -> None:
    a = Behaviour("A", preconditions=("p",))
    b = Behaviour("B", add=("p",))
    with pytest.raises(ValueError, match="gamma must be non-zero"):
        step([a, b], params=Parameters(gamma=0.0))


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"normalise": "maybe"}, "normalise"),
        ({"conflict_rule": "tyrrell"}, "conflict_rule"),
        ({"divide_by_m_goal": "half"}, "divide_by_m_goal"),
        ({"goal_count": "some"}, "goal_count"),
    ],
)
def test_spread_maes_when_option_invalid_then_value_error_names_it(
    options: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        step([Behaviour("A")], **options)


def test_m_factor_when_each_mode_then_one_over_m_one_or_average() -> None:
    assert (m_factor(Division.ON, 4), m_factor(Division.OFF, 4)) == (0.25, 1.0)
    assert m_factor(Division.AVERAGE, 4) == 0.5 * (1 + 1 / 4)


def test_division_rule_when_options_given_then_they_override_the_default() -> None:
    rule = division_rule(
        {
            "divide_by_n": "false",
            "divide_by_m_environment": "average",
            "divide_by_m_goal": False,
            "divide_by_m_predecessor": True,
            "goal_count": "full",
        },
        MAES_RULE,
    )
    assert rule == DivisionRule(
        by_n=False,
        environment=Division.AVERAGE,
        goal=Division.OFF,
        predecessor=Division.ON,
        goal_count=GoalCount.FULL,
    )
    assert division_rule({"goal_count": "none"}, GOAL_DIVISION_RULE) == TYRRELL_RULE


# --- the formulas read literally, on random networks ---------------------------------


def literal_maes(
    *,
    behaviours: Sequence[Behaviour],
    goals: Sequence[Goal],
    state: WorldState,
    activation: Mapping[str, float],
    params: Parameters,
    rule: DivisionRule,
    maes_conflicts: bool,
) -> dict[str, float]:
    """Maes' equations over every module pair, with `rule`'s divisions (no normalising)."""
    true = state.keys
    links = build_links(behaviours, goals, state)
    if rule.goal_count is GoalCount.ACYCLIC:
        g_count = acyclic_goal_counts(links)
    elif rule.goal_count is GoalCount.FULL:
        g_count = {k: len(v) for k, v in goals_by_behaviour(links).items()}
    else:
        g_count = {}

    def n_div(count: int) -> float:
        return 1 / count if rule.by_n else 1.0

    def m_div(mode: Division, m: int, who: str, g_family: bool) -> float:
        if g_family and rule.goal_count is not None:
            m = max(m, g_count.get(who, 0))
        return {Division.ON: 1 / m, Division.OFF: 1.0, Division.AVERAGE: (1 + 1 / m) / 2}[mode]

    def count(where: str, key: str, besides: Behaviour | None = None) -> int:
        return sum(1 for b in behaviours if b is not besides and key in getattr(b, where))

    alpha = {b.name: activation.get(b.name, 0.0) for b in behaviours}
    out = dict(alpha)
    phi, gamma, delta = params.phi, params.gamma, params.delta
    for a in behaviours:
        for j in a.pre_keys & true:  # input from the state
            out[a.name] += (
                phi
                * n_div(count("pre_keys", j))
                * m_div(rule.environment, len(a.pre_keys), "", False)
            )
        for g in goals:
            if not g.takes_part:
                continue
            if g.key not in true and g.key in a.add_keys:  # input from goals
                out[a.name] += (
                    gamma
                    * g.motivation
                    * n_div(count("add_keys", g.key))
                    * m_div(rule.goal, len(a.add_keys), "", False)
                )
            if g.key in true and g.key in a.delete_keys:  # taken by protected goals
                out[a.name] -= (
                    delta
                    * g.motivation
                    * n_div(count("delete_keys", g.key))
                    * m_div(rule.goal, len(a.delete_keys), "", False)
                )
        for x in behaviours:
            if x is a:
                continue
            for j in (x.pre_keys - true) & a.add_keys:  # x spreads backward to a
                out[a.name] += (
                    alpha[x.name]
                    * n_div(count("add_keys", j, x))
                    * m_div(rule.predecessor, len(a.add_keys), a.name, True)
                )
            if x.pre_keys <= true:
                for j in (x.add_keys - true) & a.pre_keys:  # x spreads forward to a
                    out[a.name] += (
                        alpha[x.name]
                        * phi
                        / gamma
                        * n_div(count("pre_keys", j, x))
                        * m_div(rule.environment, len(a.pre_keys), "", False)
                    )
            shared = x.pre_keys & true & a.delete_keys  # x takes away from a
            if shared:
                taken = sum(
                    alpha[x.name]
                    * delta
                    / gamma
                    * n_div(count("delete_keys", j, x))
                    * m_div(rule.predecessor, len(a.delete_keys), a.name, True)
                    for j in shared
                )
                if maes_conflicts:
                    mutual = bool(a.pre_keys & true & x.delete_keys)
                    if mutual and alpha[x.name] <= alpha[a.name]:
                        taken = 0.0
                    taken = max(0.0, min(taken, alpha[a.name]))
                out[a.name] -= taken
    return out


NAMES = ["p", "P ", "q", "r", "s", "t t", "T  t"]
lists = st.lists(st.sampled_from(NAMES), max_size=3)
modes = st.sampled_from(list(Division))


@st.composite
def cases(draw: st.DrawFn) -> tuple[Any, ...]:
    count = draw(st.integers(min_value=1, max_value=5))
    behaviours = [
        Behaviour(f"B{i}", tuple(draw(lists)), tuple(draw(lists)), tuple(draw(lists)))
        for i in range(count)
    ]
    goals = [
        Goal(
            f"G{i}",
            condition=draw(st.sampled_from(NAMES)),
            motivation=draw(st.sampled_from([0.0, 0.5, 1.0])),
        )
        for i in range(draw(st.integers(min_value=0, max_value=3)))
    ]
    state = WorldState(draw(st.lists(st.sampled_from(NAMES), max_size=5)))
    activation = {b.name: draw(st.floats(min_value=-20, max_value=60)) for b in behaviours}
    rule = DivisionRule(
        by_n=draw(st.booleans()),
        environment=draw(modes),
        goal=draw(modes),
        predecessor=draw(modes),
        goal_count=draw(st.sampled_from([None, GoalCount.ACYCLIC, GoalCount.FULL])),
    )
    return behaviours, goals, state, activation, rule, draw(st.booleans())


@settings(max_examples=300)
@given(cases())
def test_spread_with_rule_when_random_network_then_equals_maes_equations_read_literally(
    case: tuple[Any, ...],
) -> None:
    behaviours, goals, state, activation, rule, maes_conflicts = case
    expected = literal_maes(
        behaviours=behaviours,
        goals=goals,
        state=state,
        activation=activation,
        params=PARAMS,
        rule=rule,
        maes_conflicts=maes_conflicts,
    )
    options = {"normalise": False, "conflict_rule": "maes" if maes_conflicts else "plain"}
    arrays = BehaviourNetwork(behaviours, goals, params=PARAMS).view(state)
    python = BehaviourNetwork(behaviours, goals, params=PARAMS, options={"backend": "python"})
    with_table = python.view(state)
    # the explicit-links code path: the same links, without their table
    without_table = NetworkView.build(behaviours, goals, state, with_table.links)
    for view, backend in ((arrays, "numpy"), (with_table, "python"), (without_table, "numpy")):
        result = spread_with_rule(view, activation, PARAMS, {**options, "backend": backend}, rule)
        assert result.activation == pytest.approx(expected, abs=1e-9)


def test_spread_with_rule_when_parameters_change_on_one_view_then_plan_made_again() -> None:
    # the per-view plan is kept by rule and parameters: changing φ changes the inputs
    a = Behaviour("A", preconditions=("x",))
    net = BehaviourNetwork([a], [], params=PARAMS)
    view: NetworkView = net.view(WorldState(["x"]))
    first = spread_with_rule(view, {}, PARAMS, RAW, MAES_RULE)
    second = spread_with_rule(view, {}, replace(PARAMS, phi=30.0), RAW, MAES_RULE)
    assert (first.activation["A"], second.activation["A"]) == (10.0, 30.0)


# --- Maes' three readings (options negative_activation, conflict_limit, conflictor_n) --


@pytest.mark.parametrize("backend", ["numpy", "python"])
def test_spread_maes_when_negative_activation_clamp_then_zero_before_normalising(
    backend: str,
) -> None:
    # goal g true; A needs x (true), deletes g; B deletes g. N(g) = 2, M = #del = 1 each.
    # A: φ/(1·1) − δ/(N·M) = 10 − 30/2 = −5;  B: −30/2 = −15.
    # keep: total −20 ≤ 0, left unscaled.
    a = Behaviour("A", preconditions=("x",), delete=("g",))
    b = Behaviour("B", delete=("g",))
    kept = step([a, b], ["x", "g"], [Goal("g")], normalise=True, backend=backend)
    assert kept.activation == pytest.approx({"A": -5.0, "B": -15.0})
    # clamp: both 0, total 0: nothing to scale.
    clamped = step(
        [a, b],
        ["x", "g"],
        [Goal("g")],
        normalise=True,
        backend=backend,
        negative_activation="clamp",
    )
    assert clamped.activation == pytest.approx({"A": 0.0, "B": 0.0})
    # with α(A) = 7 carried over: A = 7 − 5 = 2, B = −15 → 0; mean π = 20 over 2 nodes:
    # scale 40 / 2 = 20 → A = 40, B = 0 (keep would give total −13: unscaled).
    carried = step(
        [a, b],
        ["x", "g"],
        [Goal("g")],
        {"A": 7.0},
        normalise=True,
        backend=backend,
        negative_activation="clamp",
    )
    assert carried.activation == pytest.approx({"A": 40.0, "B": 0.0})


@pytest.mark.parametrize("backend", ["numpy", "python"])
def test_spread_maes_when_conflict_limit_link_then_each_link_limited_on_its_own(
    backend: str,
) -> None:
    # A needs x, w (true); B deletes x, w: two conflictor links A → B, N = 1, M = #del(B) = 2.
    # Each takes α(A)·(δ/γ)/(N·M) = 40·1.5/2 = 30. A: 40 + 2·φ/(1·2) = 50.
    # pair: min(30 + 30, α(B) = 50) = 50 → B = 0; link: min(30, 50) + min(30, 50) = 60 → −10.
    a = Behaviour("A", preconditions=("x", "w"))
    b = Behaviour("B", delete=("x", "w"))
    start = {"A": 40.0, "B": 50.0}
    pair = step([a, b], ["x", "w"], activation=start, backend=backend)
    link = step([a, b], ["x", "w"], activation=start, backend=backend, conflict_limit="link")
    assert pair.activation == pytest.approx({"A": 50.0, "B": 0.0})
    assert link.activation == pytest.approx({"A": 50.0, "B": -10.0})


@pytest.mark.parametrize("backend", ["numpy", "python"])
def test_spread_maes_when_conflictor_n_all_then_source_counted_in_n(backend: str) -> None:
    # A needs x (true) and deletes it; B deletes x. Conflictor A → B for x, M = #del(B) = 1.
    # others: N = 1 (B) → takes 40·1.5/1 = 60; all: N = #U(x) = 2 (A, B) → 30.
    # A: 40 + φ/(1·1) = 50 either way.
    a = Behaviour("A", preconditions=("x",), delete=("x",))
    b = Behaviour("B", delete=("x",))
    start = {"A": 40.0, "B": 100.0}
    others = step([a, b], ["x"], activation=start, backend=backend)
    every = step([a, b], ["x"], activation=start, backend=backend, conflictor_n="all")
    assert others.activation == pytest.approx({"A": 50.0, "B": 40.0})
    assert every.activation == pytest.approx({"A": 50.0, "B": 70.0})


def test_maes_readings_when_value_unknown_then_error_names_the_option() -> None:
    for key in ("negative_activation", "conflict_limit", "conflictor_n"):
        with pytest.raises(ValueError, match=f"options.{key} must be one of"):
            step([Behaviour("A")], **{key: "sometimes"})
