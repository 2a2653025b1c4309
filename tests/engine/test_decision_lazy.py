"""What a numpy-backend `Decision` makes only when read: its energies as a dict, its
contributions; and that later decisions leave an earlier one's energies as they were."""

import contextlib

import pytest

from app.engine import kernels
from app.engine.network import BehaviourNetwork, Parameters, energy_dict
from tests.engine.test_benchmark_networks import load_benchmark

bench = load_benchmark()


def _engines() -> tuple[BehaviourNetwork, BehaviourNetwork, list]:
    network = bench.random_network(150, 8)
    make = lambda backend: BehaviourNetwork(  # noqa: E731
        network.behaviours,
        network.goals,
        strategy="maes",
        params=Parameters(max_iterations=3),
        options={"backend": backend},
    )
    return make("numpy"), make("python"), bench.fresh_states(network, 6, 2)


@pytest.mark.parametrize("compiled", [True, False])
def test_energies_when_read_later_then_as_when_decided(compiled: bool) -> None:
    fast, reference, states = _engines()
    with contextlib.nullcontext() if compiled else kernels.disabled():
        decisions = [fast.decide(state) for state in states]
        snapshots = [dict(decision.energies.items()) for decision in decisions]
        for _ in range(3):
            fast.decide(states[0])
    expected = [reference.decide(state) for state in states]
    for decision, snapshot, slow in zip(decisions, snapshots, expected, strict=True):
        table = decision.energy_dict
        assert type(table) is dict
        assert list(table) == [b.name for b in fast.behaviours]
        assert table == snapshot == dict(decision.energies)
        assert table == pytest.approx(slow.energies, rel=1e-9, abs=1e-9)
        assert decision.selected == slow.selected
        assert decision.energy_dict is table  # made once


def test_contributions_when_read_then_equal_to_python_reference() -> None:
    fast, reference, states = _engines()
    ranked = 0
    for state in states:
        decision, slow = fast.decide(state), reference.decide(state)
        assert decision.selected == slow.selected
        ranked += len(decision.contributions)
        got = [(c.type, c.source) for c in decision.contributions]
        assert got == [(c.type, c.source) for c in slow.contributions]
        assert [c.amount for c in decision.contributions] == pytest.approx(
            [c.amount for c in slow.contributions], rel=1e-9, abs=1e-9
        )
    assert ranked > 0


def test_energy_dict_when_plain_mapping_then_copy() -> None:
    given = {"a": 1.0, "b": 2.0}
    made = energy_dict(given)
    assert made == given and made is not given
