"""Force and forbid (`app.agent.control`): the engine's selection with them, the count
down, and what the robot does when a person forces or forbids a behaviour."""

from __future__ import annotations

import random
from collections.abc import Mapping
from typing import Any

import pytest

from app.agent.agent import Agent
from app.agent.control import Control
from app.engine.model import Behaviour, WorldState
from app.engine.network import BehaviourNetwork, NetworkView, Parameters, SpreadStep
from tests.agent.test_agent import small_spec


class Fixed:
    """A spreader that returns fixed activations every iteration."""

    def __init__(self, activation: Mapping[str, float]) -> None:
        self.activation = dict(activation)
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
        return SpreadStep(activation=dict(self.activation))


def network(
    monkeypatch: pytest.MonkeyPatch, activation: Mapping[str, float], backend: str
) -> tuple[BehaviourNetwork, Fixed]:
    net = BehaviourNetwork(
        [Behaviour("A"), Behaviour("B"), Behaviour("C", preconditions=("never",))],
        [],
        options={"backend": backend},
    )
    spreader = Fixed(activation)
    monkeypatch.setattr(net, "_spread", spreader)
    return net, spreader


BACKENDS = ["python", "numpy"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_decide_when_winner_forbidden_then_next_executable_wins(
    monkeypatch: pytest.MonkeyPatch, backend: str
) -> None:
    # θ = 45: A (80) would win; forbidden, B (50) is the best selectable
    net, _ = network(monkeypatch, {"A": 80.0, "B": 50.0, "C": 99.0}, backend)
    decision = net.decide(WorldState(), forbidden={"A"})
    assert decision.selected == "B"
    assert decision.energies["A"] == 80.0  # A still has its energy


@pytest.mark.parametrize("backend", BACKENDS)
def test_decide_when_every_executable_forbidden_then_nothing_selected(
    monkeypatch: pytest.MonkeyPatch, backend: str
) -> None:
    net, spreader = network(monkeypatch, {"A": 80.0, "B": 50.0}, backend)
    decision = net.decide(WorldState(), forbidden={"A", "B"})
    assert decision.selected is None
    assert spreader.calls == net.params.max_iterations


@pytest.mark.parametrize("backend", BACKENDS)
def test_decide_when_executable_behaviour_forced_then_selected_after_one_iteration(
    monkeypatch: pytest.MonkeyPatch, backend: str
) -> None:
    # B has 5 < θ = 45 and less than A; forced, it is selected at the first iteration and
    # the reset (zero) applies to it, not to A
    net, spreader = network(monkeypatch, {"A": 80.0, "B": 5.0}, backend)
    decision = net.decide(WorldState(), forced="B")
    assert (decision.selected, decision.iterations, spreader.calls) == ("B", 1, 1)
    assert net.activation.get("B") == 0.0 and net.activation.get("A") == 80.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_decide_when_forced_behaviour_not_executable_or_forbidden_then_usual_choice(
    monkeypatch: pytest.MonkeyPatch, backend: str
) -> None:
    net, _ = network(monkeypatch, {"A": 80.0, "B": 5.0, "C": 1.0}, backend)
    assert net.decide(WorldState(), forced="C").selected == "A"
    assert net.decide(WorldState(), forced="Unknown").selected == "A"
    assert net.decide(WorldState(), forced="B", forbidden={"B"}).selected == "A"


def test_control_counts_every_tick_down_and_force_and_forbid_exclude_each_other() -> None:
    control = Control()
    control.forbid("A", 2)
    control.force("B", 3)
    control.force("A", 1)  # replaces B's force and lifts A's ban
    assert (control.forced, control.forbidden) == ({"A": 1}, {})
    control.forbid("A", 2)
    control.forbid("C", 1)
    assert (control.forced, control.forbidden) == ({}, {"A": 2, "C": 1})
    control.count_down()
    assert control.view() == {"forced": [], "forbidden": [{"behaviour": "A", "ticks": 1}]}
    control.count_down()
    assert control.view() == {"forced": [], "forbidden": []}
    with pytest.raises(KeyError):
        control.release("A")
    for bad in (0, -1, 100_001, True, 2.5):
        with pytest.raises(ValueError, match="whole number"):
            control.forbid("A", bad)  # type: ignore[arg-type]


# --- the robot ----------------------------------------------------------------------------


def before_pick_up() -> Agent:
    """The small sugar world at the tick after which the baseline selects Pick up Sugar
    for the first time (exploring brought the robot next to the sugar: tick 7)."""
    probe = Agent.from_scenario(small_spec(), seed=0)
    ticks = 0
    while probe.tick().selected != "Pick up Sugar":
        ticks += 1
        assert ticks < 100
    agent = Agent.from_scenario(small_spec(), seed=0)
    for _ in range(ticks):
        agent.tick()
    return agent


def selections(agent: Agent, count: int) -> list[str | None]:
    return [agent.tick().selected for _ in range(count)]


def ticks_to_sweeten(agent: Agent, limit: int = 200) -> int:
    for n in range(1, limit + 1):
        agent.tick()
        if agent.objective_completed():
            return n
    raise AssertionError("Sweeten not completed")


def test_forbidding_pick_up_keeps_the_robot_from_it_for_those_ticks_then_it_fetches_it() -> None:
    baseline = before_pick_up()
    forbidden = Agent.restore(small_spec(), baseline.snapshot())
    forbidden.forbid("Pick up Sugar", 5)
    assert ticks_to_sweeten(baseline) == 2  # Pick up Sugar, Add Sugar
    records = [forbidden.tick() for _ in range(5)]
    assert "Pick up Sugar" not in [r.selected for r in records]
    assert all(r.control["forbidden"] == ["Pick up Sugar"] for r in records)
    assert records[0].control["left"]["forbidden"] == [{"behaviour": "Pick up Sugar", "ticks": 4}]
    assert records[-1].control["left"] == {"forced": [], "forbidden": []}
    later = [forbidden.tick() for _ in range(40)]
    assert "Pick up Sugar" in [r.selected for r in later]  # the ban is over
    assert forbidden.objective_completed()


def test_forcing_explore_makes_the_robot_explore_instead_of_taking_the_sugar() -> None:
    baseline = before_pick_up()
    agent = Agent.restore(small_spec(), baseline.snapshot())
    assert baseline.tick().selected == "Pick up Sugar"
    agent.force("Move to Unexplored", 4)
    records = [agent.tick() for _ in range(4)]
    assert all("Unexplored" in r.state for r in records)  # executable throughout
    assert [r.selected for r in records] == ["Move to Unexplored"] * 4
    assert [r.control["forced_selected"] for r in records] == [True] * 4
    assert agent.control.forced == {}
    assert not agent.objective_completed()


def test_forcing_a_behaviour_that_is_not_executable_waits_and_changes_nothing() -> None:
    baseline = before_pick_up()
    forced = Agent.restore(small_spec(), baseline.snapshot())
    forced.force("Add Sugar", 1)  # needs Have Sugar: not executable yet
    record = forced.tick()
    assert record.selected == baseline.tick().selected == "Pick up Sugar"
    assert (record.control["forced"], record.control["forced_selected"]) == ("Add Sugar", False)


def test_a_behaviour_forbidden_before_it_is_learned_is_never_selected_once_learned() -> None:
    agent = Agent.from_scenario(small_spec(), seed=0)
    agent.forbid("Pick up Sugar", 10)  # taught by the sugar's tag at tick 7
    records = [agent.tick() for _ in range(10)]
    assert "Pick up Sugar" in agent.manager.behaviours
    assert "Pick up Sugar" not in [r.selected for r in records]
    with pytest.raises(ValueError, match="behaviour name"):
        agent.force("", 3)


def test_a_snapshot_mid_force_continues_the_same_run_with_its_breakpoints() -> None:
    agent = before_pick_up()
    agent.force("Move to Unexplored", 4)
    agent.add_breakpoint({"kind": "behaviour_selected", "behaviour": "Add Sugar"})
    agent.tick()
    agent.tick()
    copy = Agent.restore(small_spec(), agent.snapshot())
    a = [agent.tick().as_dict() for _ in range(40)]
    b = [copy.tick().as_dict() for _ in range(40)]
    assert a == b
    hits = [h for r in a for h in r["breakpoints"]]
    assert [h["reason"] for h in hits] == ["Add Sugar selected"]
    assert copy.control_view()["breakpoints"][0]["hits"] == 1
