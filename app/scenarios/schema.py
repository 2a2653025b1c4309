"""The scenario schema (pydantic); `dbn schema` prints its JSON Schema.

A scenario names a strategy with its parameters and options, the true propositions of
the initial state, goals, behaviours and optionally explicit links. Grid-world
scenarios add a `world` section (map, objects and their wireless tags), validated by
`app.sim` / `app.agent` and kept here as an open mapping so the engine-only scenarios
stay small.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from app.agent.ontology import OntologySpec
from app.engine.model import MAX_ALTERNATIVES, AnyOf, Behaviour, Precondition
from app.engine.network import Parameters
from app.engine.vocabulary import LinkType, Strategy
from app.scenarios.options import (
    RECOMMENDED_STRATEGY,
    OptionsSpec,
    with_recommended_configuration,
)
from app.scenarios.subnetworks import duplicate_names, network_problem
from app.sim.faults import FaultRates
from app.sim.world import Action

_NAME = Field(min_length=1, max_length=200)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ParamsSpec(_Strict):
    """Global parameters (§2.2.4.2.4). Omitted keys take the engine defaults."""

    phi: float = Field(Parameters.phi, description="φ: environment input and successor links")
    gamma: float = Field(Parameters.gamma, description="γ: goal input and predecessor links")
    delta: float = Field(Parameters.delta, description="δ: protected goals and conflictor links")
    theta: float = Field(Parameters.theta, description="θ: initial selection threshold")
    pi: float = Field(Parameters.pi, description="π: mean activation after normalisation")
    threshold_decay: float = Field(
        Parameters.threshold_decay, ge=0, lt=1, description="fraction θ drops per fruitless step"
    )
    max_iterations: int = Field(Parameters.max_iterations, ge=1, le=100_000)

    def to_parameters(self) -> Parameters:
        return Parameters(**self.model_dump())


class GoalSpec(_Strict):
    name: str = _NAME
    condition: str | None = Field(None, description="proposition wanted true; default: name")
    motivation: float = Field(1.0, ge=0, allow_inf_nan=False)


class AnyOfSpec(_Strict):
    """An OR precondition entry: holds when one of its alternatives is true (§7.3.3)."""

    model_config = ConfigDict(extra="forbid", frozen=True, serialize_by_alias=True)
    alternatives: list[str] = Field(
        alias="any",
        min_length=1,
        max_length=MAX_ALTERNATIVES,
        description="propositions of which one suffices",
    )

    def to_entry(self) -> AnyOf:
        return AnyOf(tuple(self.alternatives))


class BehaviourSpec(_Strict):
    name: str = _NAME
    preconditions: list[str | AnyOfSpec] = Field(
        default_factory=list,
        description='propositions that must be true; an entry {"any": ["Have Key", "Have '
        'Code"]} holds when one of its alternatives is true',
    )
    add: list[str] = Field(default_factory=list)
    delete: list[str] = Field(default_factory=list)
    action: dict[str, Any] | None = Field(
        None,
        description='simulator action as data, e.g. {"type": "go_to", "target": "Eggs"}, '
        '{"type": "put_down"}',
    )

    network: NetworkSpec | None = Field(
        None,
        description="a high-level behaviour's own sub-network (goals and behaviours, "
        "nested at most 3 deep): while the behaviour is selected its sub-network chooses "
        "what runs; it succeeds (its add and delete lists apply) when every sub-goal holds; "
        "an empty add list means the sub-goals' conditions; no action of its own",
    )

    @field_validator("action")
    @classmethod
    def _understood(cls, value: dict[str, Any] | None) -> dict[str, Any] | None:
        """The simulator must understand the action (type, target), as on a tag."""
        if value is not None:
            Action.from_data(value)
        return value

    @field_validator("preconditions")
    @classmethod
    def _entries(cls, value: list[str | AnyOfSpec]) -> list[str | AnyOfSpec]:
        """Each proposition in one entry only (`model.Behaviour`)."""
        Behaviour("check", tuple(entries(value)))
        return value

    @model_validator(mode="after")
    def _acts_through_network(self) -> BehaviourSpec:
        if self.network is not None and self.action is not None:
            raise ValueError("a behaviour with a network acts through it and has no action")
        return self


class NetworkSpec(_Strict):
    """A sub-network (`app.agent.hierarchy`): its goals and the behaviours that serve them."""

    goals: list[GoalSpec] = Field(min_length=1, max_length=32)
    behaviours: list[BehaviourSpec] = Field(min_length=1, max_length=64)

    @model_validator(mode="after")
    def _unique_names(self) -> NetworkSpec:
        for kind, names in (
            ("goal", [g.name for g in self.goals]),
            ("behaviour", [b.name for b in self.behaviours]),
        ):
            twice = duplicate_names(names)
            if twice:
                raise ValueError(f"duplicate {kind} names in the network: {twice}")
        return self


BehaviourSpec.model_rebuild()


def entries(preconditions: list[str | AnyOfSpec]) -> list[Precondition]:
    """The engine's precondition entries of a validated list."""
    return [p if isinstance(p, str) else p.to_entry() for p in preconditions]


Probability = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]


class FaultsSpec(_Strict):
    """Injected faults of table 3-1 (grid scenarios), each a probability; default none.

    Drawn from a random stream of their own seeded by the run seed (`app.sim.faults`).
    """

    action_failure: Probability = Field(
        0.0, description="the selected behaviour's action is not carried out"
    )
    detection_failure: Probability = Field(
        0.0, description="an object coming into sensing range is not seen"
    )
    tag_failure: Probability = Field(
        0.0, description="a tag read returns corrupt bytes (rejected, read again)"
    )
    action_failure_by_behaviour: dict[str, Probability] = Field(
        default_factory=dict,
        description="behaviour name -> its own action failure probability",
    )

    def to_rates(self) -> FaultRates:
        return FaultRates(
            action_failure=self.action_failure,
            detection_failure=self.detection_failure,
            tag_failure=self.tag_failure,
            action_failure_by_behaviour=dict(self.action_failure_by_behaviour),
        )


class LinkSpec(_Strict):
    source: str = _NAME
    target: str = _NAME
    type: LinkType


class ScenarioSpec(_Strict):
    """A complete, reproducible experiment: strategy, parameters, world and network."""

    name: str = _NAME
    description: str = ""
    strategy: Strategy = Field(
        RECOMMENDED_STRATEGY,
        description="omitted: the recommended strategy, params and options "
        "(app.scenarios.options.RECOMMENDED_*) are used",
    )
    params: ParamsSpec = Field(default_factory=ParamsSpec)
    options: OptionsSpec = Field(
        default_factory=OptionsSpec, description="strategy, selection and agent options"
    )
    state: list[str] = Field(default_factory=list, description="initially true propositions")
    ontology: OntologySpec | None = Field(
        None,
        description="synonyms and is_a of the terms in propositions (app.agent.ontology); "
        "tags may carry their own",
    )
    goals: list[GoalSpec] = Field(default_factory=list)
    behaviours: list[BehaviourSpec] = Field(default_factory=list)
    links: list[LinkSpec] | None = Field(
        None, description="explicit links between named nodes instead of derived ones"
    )
    ticks: int = Field(100, ge=1, le=1_000_000, description="default tick limit of `dbn run`")
    seed: int = Field(0, description="default seed")
    world: dict[str, Any] | None = Field(
        None, description="grid world: map, objects, wireless tags, robot (grid scenarios)"
    )
    faults: FaultsSpec = Field(
        default_factory=FaultsSpec, description="injected faults of table 3-1 (grid scenarios)"
    )
    script: list[dict[str, Any]] = Field(
        default_factory=list, description="timed user actions (grid scenarios)"
    )
    expected: dict[str, Any] | None = Field(
        None, description="documentation of what the scenario is expected to show"
    )

    @model_validator(mode="before")
    @classmethod
    def _recommended_configuration(cls, data: Any) -> Any:
        return with_recommended_configuration(data) if isinstance(data, dict) else data

    @field_validator("behaviours")
    @classmethod
    def _unique_behaviours(cls, value: list[BehaviourSpec]) -> list[BehaviourSpec]:
        names = [b.name for b in value]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"duplicate behaviour names: {duplicates}")
        return value

    @model_validator(mode="after")
    def _bounded_networks(self) -> ScenarioSpec:
        problem = network_problem(self.behaviours)
        if problem is not None:
            raise ValueError(problem)
        return self

    @model_validator(mode="after")
    def _links_name_nodes(self) -> ScenarioSpec:
        if self.links is not None:
            known = {b.name for b in self.behaviours} | {g.name for g in self.goals}
            unknown = sorted({n for link in self.links for n in (link.source, link.target)} - known)
            if unknown and self.behaviours:
                raise ValueError(f"links name unknown nodes: {unknown}")
        return self


ACTION_HELP = {
    "explore": "one step towards the closest reachable unexplored area",
    "go_to": "one step along the path planned on the memory map to a cell next to `target`",
    "pick_up": "take the adjacent `target` into the robot's single hand",
    "put_down": "put the held object (or `target`) on a free neighbouring cell",
    "use": "use up `target` (held or adjacent); it leaves the world",
    "wait": "stay; the behaviour's effects are its add and delete lists only",
}


def json_schema() -> dict[str, Any]:
    """The published JSON Schema of a scenario file, with the grid world described.

    `world` stays an open mapping in `ScenarioSpec` (the simulator validates it, and the
    scenario layer does not import it), so its schema, its objects' wireless tags and every
    action type the simulator understands are filled in here.
    """
    from app.agent.tags import WirelessTag
    from app.agent.world_spec import WorldSpec
    from app.sim.world import ActionType

    schema = ScenarioSpec.model_json_schema()
    defs: dict[str, Any] = schema.setdefault("$defs", {})
    for model in (WorldSpec, WirelessTag):
        part = model.model_json_schema(ref_template="#/$defs/{model}")
        defs.update(part.pop("$defs", {}))
        defs[model.__name__] = part
    types = [t.value for t in ActionType]
    defs["Action"] = {
        "type": "object",
        "description": "what the robot does when the behaviour is selected: "
        + "; ".join(f"{t}: {ACTION_HELP.get(t, '')}" for t in types),
        "properties": {"type": {"enum": types}, "target": {"type": "string"}},
        "required": ["type"],
        "additionalProperties": False,
    }
    defs["ObjectEntry"]["properties"]["tag"] = {
        "description": "the object's wireless tag (figure 3-3), as JSON or as its text; "
        "validated when the robot reads it",
        "anyOf": [{"$ref": "#/$defs/WirelessTag"}, {"type": "string"}, {"type": "null"}],
    }
    schema["properties"]["world"] = {
        "description": "grid world: map, objects and their wireless tags (grid scenarios)",
        "anyOf": [{"$ref": "#/$defs/WorldSpec"}, {"type": "null"}],
    }
    for behaviour in ("BehaviourSpec", "TagBehaviour"):
        defs[behaviour]["properties"]["action"] = {
            "anyOf": [{"$ref": "#/$defs/Action"}, {"type": "null"}]
        }
    return schema
