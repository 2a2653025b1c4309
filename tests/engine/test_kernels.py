"""The compiled loops (`app.engine.kernels`) against the numpy backend's array operations.

The masks and sums of a plan are equal bit for bit (the loops sum in `np.bincount`'s
order); an iteration's energies differ only by the normalising total's summation order.
"""

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.engine import kernels
from app.engine.arrays import (
    ArrayActivation,
    best_executable,
    candidates,
    compiled_iteration,
    plan_arrays,
    spread_arrays,
)
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, Parameters
from app.engine.selection import TIE_TOLERANCE, choose
from tests.engine.test_benchmark_networks import load_benchmark

bench = load_benchmark()

pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")

OPTION_SETS = [
    {},
    {"negative_activation": "clamp", "conflict_limit": "link"},
    {"conflict_rule": "plain", "normalise": False, "conflictor_n": "all"},
]
"""The engine's default, Maes' clamp and per-link limit, and the plain rule unnormalised."""

PLAN_FIELDS = (
    "external",
    "environment",
    "environment_on",
    "goal_on",
    "spread_on",
    "spread_weight",
    "conflict_on",
    "pair_coefficient",
    "pair_active",
    "pair_mutual",
)


def _engine(
    options: dict[str, object], size: int = 300
) -> tuple[BehaviourNetwork, list[WorldState]]:
    """`bench_decision`'s seeded random network of `size` behaviours and four fresh states."""
    network = bench.random_network(size, 3)
    engine = BehaviourNetwork(
        network.behaviours,
        network.goals,
        strategy="maes",
        params=Parameters(max_iterations=1),
        options=options,
    )
    return engine, bench.fresh_states(network, 4, 5)


@pytest.mark.parametrize("options", OPTION_SETS)
def test_plan_and_iteration_when_compiled_then_equal_to_array_operations(
    options: dict[str, object],
) -> None:
    engine, states = _engine(options)
    rng = np.random.default_rng(0)
    for state in states:
        views = {}
        for compiled in (True, False):
            with kernels.disabled() if not compiled else contextlib.nullcontext():
                view = engine.view(state)
                plan = plan_arrays(view, engine.params, engine.spread_options)
                assert (view.arrays.gathered is None) is compiled
                views[compiled] = (view, plan)
        (fast_view, fast), (slow_view, slow) = views[True], views[False]
        assert np.array_equal(fast_view.arrays.executable, slow_view.arrays.executable)
        assert np.array_equal(fast_view.arrays.truth, slow_view.arrays.truth)
        for name in PLAN_FIELDS:
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
        previous = rng.normal(0.0, 30.0, len(fast.names))
        steps = {}
        for compiled, view in ((True, fast_view), (False, slow_view)):
            with kernels.disabled() if not compiled else contextlib.nullcontext():
                activation = ArrayActivation(view.arrays.pool, previous.copy())
                steps[compiled] = spread_arrays(
                    view, activation, engine.params, engine.spread_options
                )
        assert np.allclose(
            steps[True].activation.array, steps[False].activation.array, rtol=1e-13, atol=0
        )
        winner = max(range(len(fast.names)), key=lambda i: steps[True].activation.array[i])
        name = fast.names[winner]
        assert steps[True].contributions.get(name) == pytest.approx(
            steps[False].contributions.get(name), rel=1e-12
        )


@pytest.mark.parametrize("options", OPTION_SETS)
def test_step_when_plan_kept_inside_then_equal_to_iterate_on_the_plan_bit_for_bit(
    options: dict[str, object],
) -> None:
    """`kernels.step` (what `spread_arrays` calls) and `kernels.iterate` on `kernels.plan`'s
    arrays: the same activation and the same taken per pair, to the last bit."""
    engine, states = _engine(options)
    params, opts = engine.params, engine.spread_options
    rng = np.random.default_rng(1)
    for state in states:
        view = engine.view(state)
        pool = view.arrays.pool
        previous = rng.normal(0.0, 30.0, len(pool.names))
        stepped = spread_arrays(view, ArrayActivation(pool, previous), params, opts)
        plan = plan_arrays(view, params, opts)
        new, taken = compiled_iteration(pool, plan, previous, params, opts)
        assert np.array_equal(stepped.activation.array, new)
        assert np.array_equal(stepped.contributions._taken, taken)
        assert np.count_nonzero(taken) > 0


def test_decide_when_compiled_then_same_selection_and_energies_as_array_operations() -> None:
    engine, states = _engine({}, size=200)
    other, _ = _engine({}, size=200)
    for state in states:
        fast = engine.decide(state)
        with kernels.disabled():
            slow = other.decide(state)
        assert fast.selected == slow.selected
        assert fast.energies == pytest.approx(slow.energies, rel=1e-12)
        assert fast.executable == slow.executable


def test_kernels_when_behaviour_without_lists_then_decides() -> None:
    """Empty families: no preconditions (always executable), nothing added or deleted."""
    engine = BehaviourNetwork(
        [Behaviour("idle"), Behaviour("wave", add=("waved",))],
        [Goal("greet", "waved")],
    )
    decision = engine.decide(WorldState())
    assert decision.selected == "wave"
    assert set(decision.energies) == {"idle", "wave"}


def test_warm_when_called_then_every_loop_ready() -> None:
    kernels.warm()
    assert set(kernels.compiled()) == {"activate", "plan", "iterate", "step", "above", "best"}


def test_environment_switch_when_off_then_not_available() -> None:
    code = "from app.engine import kernels; print(kernels.available())"
    root = Path(__file__).resolve().parents[2]
    for value, expected in (("0", "False"), ("1", "True")):
        result = subprocess.run(
            [sys.executable, "-c", code],
            env={**os.environ, "DBN_KERNELS": value},
            capture_output=True,
            text=True,
            cwd=root,
            check=True,
        )
        assert result.stdout.strip() == expected


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        ((), False),  # dbn-cake spreads with packets
        (("strategy=maes",), True),
        (("strategy=tyrrell",), True),
        (("strategy=maes", "options.backend=python"), False),
    ],
)
def test_agent_when_strategy_then_says_whether_it_uses_the_loops(
    overrides: tuple[str, ...], expected: bool
) -> None:
    """What the service's runner reads to ready the loops before its first tick."""
    from app.agent.agent import Agent
    from app.scenarios.loader import load_scenario

    agent = Agent(load_scenario("dbn-cake", overrides), seed=0)
    assert agent.uses_compiled_loops is expected
    with kernels.disabled():
        assert agent.uses_compiled_loops is False


def test_best_when_ties_and_threshold_then_same_pick_as_choose_over_candidates() -> None:
    """`arrays.best_executable` (one compiled scan) and `selection.choose` over
    `arrays.candidates` pick the same behaviour, ties within the tolerance included."""
    engine, states = _engine({}, size=120)
    rng = np.random.default_rng(4)
    for state in states:
        view = engine.view(state)
        active = view.arrays
        pool = active.pool
        for _ in range(50):
            energy = rng.choice([0.0, 5.0, 5.0 + TIE_TOLERANCE / 2, 7.0, -1.0], len(pool.names))
            energy += rng.normal(0.0, 1e-3, len(energy)) * rng.integers(0, 2, len(energy))
            activation = ArrayActivation(pool, energy)
            threshold = float(rng.choice([0.0, 5.0, 6.9, 100.0]))
            found = candidates(
                active, activation, threshold, committed=(), bonus=0.0, tolerance=TIE_TOLERANCE
            )
            expected = choose(found, threshold)
            assert best_executable(active, activation, threshold, tolerance=TIE_TOLERANCE) == (
                expected
            )
            with kernels.disabled():
                assert (
                    best_executable(active, activation, threshold, tolerance=TIE_TOLERANCE)
                    == expected
                )
