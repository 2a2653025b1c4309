"""The numpy backend (`app.engine.arrays`) against the python reference (`spreading.maes`).

On random networks built from lists, with every option of the Maes-family strategies
drawn, both backends give the same energies (to 1e-9, or 1e-12 relative where energies
grow without normalisation: only the order of summation differs), the same selected
behaviour, the
same contributions and the same links, decision after decision on changing states.
The numpy backend runs both ways: with its compiled loops (`kernels`) and with array
operations only. Preconditions include OR entries (`{"any": [...]}`) and states partly
true propositions (graded observations), so both backends also agree on (OR-1)–(OR-3) of `links`.
"""

import contextlib
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.engine import kernels
from app.engine.model import AnyOf, Behaviour, Goal, Precondition, WorldState
from app.engine.network import BehaviourNetwork, Parameters

NAMES = ["p", "q", "r", "s", "t", "u"]
MODES = st.sampled_from(["on", "off", "average"])


@st.composite
def precondition_lists(draw: st.DrawFn) -> tuple[Precondition, ...]:
    """Up to four entries over distinct propositions, some of them OR entries."""
    names = draw(st.lists(st.sampled_from(NAMES), max_size=5, unique=True))
    entries: list[Precondition] = []
    while names and len(entries) < 4:
        size = draw(st.integers(min_value=1, max_value=min(3, len(names))))
        taken, names = names[:size], names[size:]
        entries.append(taken[0] if size == 1 else AnyOf(tuple(taken)))
    return tuple(entries)


@st.composite
def states_of(draw: st.DrawFn) -> WorldState:
    true = draw(st.lists(st.sampled_from(NAMES), max_size=6))
    degrees = {}
    if draw(st.booleans()):
        degrees = draw(
            st.dictionaries(st.sampled_from(NAMES), st.sampled_from([0.25, 0.5, 0.9]), max_size=3)
        )
    return WorldState(true, degrees)


@st.composite
def networks(draw: st.DrawFn) -> tuple[list[Behaviour], list[Goal], list[WorldState]]:
    count = draw(st.integers(min_value=1, max_value=7))
    behaviours = [
        Behaviour(
            f"B{i}",
            preconditions=draw(precondition_lists()),
            add=tuple(draw(st.lists(st.sampled_from(NAMES), max_size=3, unique=True))),
            delete=tuple(draw(st.lists(st.sampled_from(NAMES), max_size=2, unique=True))),
        )
        for i in range(count)
    ]
    goals = [
        Goal(
            f"G{i}",
            draw(st.sampled_from(NAMES)),
            motivation=draw(st.sampled_from([0.0, 0.5, 1.0, 2.0])),
        )
        for i in range(draw(st.integers(min_value=0, max_value=3)))
    ]
    states = [draw(states_of()) for _ in range(draw(st.integers(min_value=1, max_value=4)))]
    return behaviours, goals, states


@st.composite
def option_sets(draw: st.DrawFn, behaviours: list[Behaviour]) -> dict[str, Any]:
    options: dict[str, Any] = {
        "normalise": draw(st.booleans()),
        "conflict_rule": draw(st.sampled_from(["maes", "plain"])),
        "negative_activation": draw(st.sampled_from(["keep", "clamp"])),
        "conflict_limit": draw(st.sampled_from(["pair", "link"])),
        "conflictor_n": draw(st.sampled_from(["others", "all"])),
        "reset": draw(st.sampled_from(["zero", "all", "mean", "none"])),
        "commitment": draw(st.sampled_from([0.0, 0.5, 1.5])),
    }
    for key in ("divide_by_m_environment", "divide_by_m_goal", "divide_by_m_predecessor"):
        if draw(st.booleans()):
            options[key] = draw(MODES)
    if draw(st.booleans()):
        options["divide_by_n"] = draw(st.booleans())
    if draw(st.booleans()):
        options["goal_count"] = draw(st.sampled_from(["acyclic", "full", "none"]))
    if draw(st.booleans()):
        options["environment_weights"] = {
            b.name: draw(st.sampled_from([0.0, 0.5, 2.0])) for b in behaviours
        }
    return options


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled loops", "array operations"])
@settings(max_examples=200, deadline=None)
@given(data=st.data(), network=networks())
def test_backends_when_random_network_and_options_then_same_energies_and_selection(
    compiled: bool,
    data: st.DataObject,
    network: tuple[list[Behaviour], list[Goal], list[WorldState]],
) -> None:
    if compiled and not kernels.available():
        pytest.skip("numba is not installed")
    with contextlib.nullcontext() if compiled else kernels.disabled():
        _same_as_reference(data, network)


def _same_as_reference(
    data: st.DataObject, network: tuple[list[Behaviour], list[Goal], list[WorldState]]
) -> None:
    behaviours, goals, states = network
    strategy = data.draw(st.sampled_from(["maes", "tyrrell", "goal_division"]))
    options = data.draw(option_sets(behaviours))
    params = Parameters(
        theta=data.draw(st.sampled_from([5.0, 45.0])),
        max_iterations=data.draw(st.integers(min_value=1, max_value=6)),
    )
    nets = {
        backend: BehaviourNetwork(
            behaviours,
            goals,
            strategy=strategy,
            params=params,
            options={**options, "backend": backend},
        )
        for backend in ("numpy", "python")
    }
    assert nets["numpy"].uses_arrays and not nets["python"].uses_arrays
    committed = [behaviours[0].name]
    for state in states:
        fast = nets["numpy"].decide(state, committed=committed)
        slow = nets["python"].decide(state, committed=committed)
        assert dict(fast.energies) == pytest.approx(dict(slow.energies), abs=1e-9, rel=1e-12)
        assert fast.selected == slow.selected
        assert (fast.iterations, fast.executable) == (slow.iterations, slow.executable)
        assert fast.threshold == pytest.approx(slow.threshold)
        assert fast.bonus == pytest.approx(slow.bonus, abs=1e-9, rel=1e-12)
        assert {(c.type, c.source): c.amount for c in fast.contributions} == pytest.approx(
            {(c.type, c.source): c.amount for c in slow.contributions}, abs=1e-9, rel=1e-12
        )
        assert fast.links == slow.links
        assert [link.goals for link in fast.links] == [link.goals for link in slow.links]
        assert dict(nets["numpy"].activation) == pytest.approx(
            dict(nets["python"].activation), abs=1e-9, rel=1e-12
        )


def test_backend_option_when_unknown_then_clear_error() -> None:
    with pytest.raises(ValueError, match="options.backend must be one of 'numpy', 'python'"):
        BehaviourNetwork([Behaviour("A")], [], options={"backend": "fortran"})


def test_backend_when_explicit_links_then_python_reference_used() -> None:
    net = BehaviourNetwork([Behaviour("A"), Behaviour("B")], [], links=[("successor", "A", "B")])
    assert net.uses_arrays  # asked for, but explicit links have no lists to index
    assert net.view(WorldState()).arrays is None
