"""The agent's hook for a policy outside the network: `Agent.prepare` and `Choice`."""

from __future__ import annotations

from app.agent.agent import Agent, Choice
from app.scenarios.loader import load_scenario


def test_prepare_when_called_twice_then_one_tick_identical_to_a_plain_tick() -> None:
    spec = load_scenario("dbn-cake")
    plain, prepared = Agent.from_scenario(spec, seed=2), Agent.from_scenario(spec, seed=2)

    for _ in range(40):
        first = prepared.prepare()
        assert prepared.prepare() is first
        assert prepared.tick().as_dict() == plain.tick().as_dict()


def test_choice_when_executable_then_it_runs_and_no_energy_is_spread() -> None:
    agent = Agent.from_scenario(load_scenario("dbn-cake"), seed=0)

    result = agent.tick(Choice("Move to Unexplored"))

    assert result.selected == "Move to Unexplored"
    assert result.energies == {}
    assert result.action_ok
    assert result.position != agent.sim.config.robot


def test_choice_when_none_or_not_executable_then_the_robot_waits() -> None:
    agent = Agent.from_scenario(load_scenario("dbn-cake"), seed=0)
    start = agent.sim.state().robot

    waited = agent.tick(Choice(None))
    refused = agent.tick(Choice("Bake"))

    assert waited.selected is None and waited.message == "" and waited.position == start
    assert refused.selected is None and refused.position == start
    assert refused.message == "chosen behaviour 'Bake' is not in the network"
    assert not refused.action_ok
