"""The benchmark's random network generator (benchmarks/bench_decision.py): seeded, in bounds."""

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from app.engine.model import normalise


def load_benchmark() -> ModuleType:
    """benchmarks/ is run as `python -m benchmarks.bench_decision`, not installed: load it."""
    name = "bench_decision_under_test"
    if name in sys.modules:
        return sys.modules[name]
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_decision.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while being made
    spec.loader.exec_module(module)
    return module


bench = load_benchmark()


def describe(network: Any) -> tuple[object, ...]:
    return (
        [(b.name, b.preconditions, b.add, b.delete) for b in network.behaviours],
        [(g.name, g.condition, g.motivation) for g in network.goals],
        network.state.names(),
    )


def test_random_network_when_same_seed_then_identical() -> None:
    assert describe(bench.random_network(200, seed=3)) == describe(
        bench.random_network(200, seed=3)
    )


def test_random_network_when_other_seed_then_different() -> None:
    assert describe(bench.random_network(200, seed=3)) != describe(
        bench.random_network(200, seed=4)
    )


@pytest.mark.parametrize(("size", "seed"), [(1, 0), (10, 1), (100, 2), (1000, 3)])
def test_random_network_when_generated_then_lists_respect_the_stated_bounds(
    size: int, seed: int
) -> None:
    network = bench.random_network(size, seed)
    vocabulary = set(network.vocabulary)
    assert len(network.behaviours) == size
    assert len(vocabulary) == max(size, 8)  # about as large as the number of behaviours
    assert len({b.name for b in network.behaviours}) == size
    for b in network.behaviours:
        pre, add, delete = set(b.preconditions), set(b.add), set(b.delete)
        assert 1 <= len(b.preconditions) == len(pre) <= 4
        assert 1 <= len(b.add) == len(add) <= 3
        assert 0 <= len(b.delete) == len(delete) <= 2
        assert not pre & add and not add & delete
        assert pre | add | delete <= vocabulary
    conditions = [g.condition for g in network.goals]
    assert len(conditions) == len(set(conditions)) == min(5, len(vocabulary))
    assert all(0.5 <= g.motivation <= 1.5 for g in network.goals)
    assert {normalise(p) for p in network.state} <= vocabulary


def test_random_network_when_large_then_state_is_about_half_true() -> None:
    # each proposition true with probability ½: 10 000 draws stay within 5 000 ± 300
    network = bench.random_network(10000, seed=0)
    assert abs(len(network.state) - 5000) < 300


def test_growth_when_times_scale_then_exponent_of_the_power_law() -> None:
    assert bench.growth(0.001, 0.01, 100, 1000) == pytest.approx(1.0)  # linear
    assert bench.growth(0.001, 0.1, 100, 1000) == pytest.approx(2.0)  # quadratic
    assert bench.growth(0.0, 0.1, 100, 1000) is None


def test_main_when_json_then_one_row_per_strategy_and_size(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert bench.main(["--sizes", "10,20", "--strategies", "maes", "--repeats", "1", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    rows = document["rows"]
    assert [(r["strategy"], r["behaviours"]) for r in rows] == [
        ("maes", 10),
        ("maes", 20),
        ("maes/python", 10),
        ("maes/python", 20),
        ("(baseline)", 10),
        ("(baseline)", 20),
    ]
    baseline = {r["behaviours"]: r["median_ms"] for r in rows if r["strategy"] == "(baseline)"}
    for r in rows:  # ratios are to the baseline of the same size, in the same run
        assert r["ratio"] == pytest.approx(r["median_ms"] / baseline[r["behaviours"]])
    assert all(r["links"] > 0 and r["median_ms"] > 0 for r in rows)
    assert rows[0]["growth_per_link"] is None and rows[1]["growth_per_link"] is not None


def test_fresh_states_when_drawn_then_each_repeat_differs_and_seed_repeats_them() -> None:
    network = bench.random_network(200, seed=0)
    states = bench.fresh_states(network, 4, seed=0)
    assert len({s.keys for s in states}) == 4  # no repeat decides on a state seen before
    assert states == bench.fresh_states(network, 4, seed=0)
