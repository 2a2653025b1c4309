"""Turning a validated scenario into engine objects."""

from __future__ import annotations

from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork
from app.engine.vocabulary import Strategy
from app.scenarios.schema import BehaviourSpec, GoalSpec, ScenarioSpec, entries


def behaviour_from_spec(spec: BehaviourSpec) -> Behaviour:
    """The engine's behaviour; a high-level one (with a `network`) whose add list is empty
    adds its sub-goals' conditions (`app.agent.hierarchy`)."""
    add = tuple(spec.add)
    if not add and spec.network is not None:
        add = tuple(g.condition or g.name for g in spec.network.goals)
    return Behaviour(
        name=spec.name,
        preconditions=tuple(entries(spec.preconditions)),
        add=add,
        delete=tuple(spec.delete),
        action=spec.action,
    )


def goal_from_spec(spec: GoalSpec) -> Goal:
    return Goal(name=spec.name, condition=spec.condition or spec.name, motivation=spec.motivation)


def initial_state(spec: ScenarioSpec) -> WorldState:
    return WorldState(spec.state)


def network_from_spec(
    spec: ScenarioSpec, *, seed: int | None = None, strategy: Strategy | str | None = None
) -> BehaviourNetwork:
    """The scenario's behaviour network; `seed` and `strategy` override the scenario's."""
    links = (
        [(link.type, link.source, link.target) for link in spec.links]
        if spec.links is not None
        else None
    )
    return BehaviourNetwork(
        [behaviour_from_spec(b) for b in spec.behaviours],
        [goal_from_spec(g) for g in spec.goals],
        strategy=strategy or spec.strategy,
        params=spec.params.to_parameters(),
        options=spec.options.as_dict(),
        links=links,
        seed=spec.seed if seed is None else seed,
    )
