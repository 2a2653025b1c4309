"""Every scenario option in one typed model (`OptionsSpec`), and the recommended configuration.

Options used to be an untyped mapping read with `.get()` in five modules, so a misspelt
name (`comitment`) ran without a word. `OptionsSpec` names every option the engine, the
selection and the agent read, with its type and range; an unknown name is an error that
names it, suggests the closest known name and lists the allowed ones. Numbers and flags are
strict (`true` is no number, `"1"` no flag). Only the options a scenario sets are handed
on (`as_dict`), so each module keeps its documented default.

`RECOMMENDED` is the configuration a grid scenario gets when it names no strategy: the
one that works best in the worlds measured (today dbn-cake's block, README "The dynamic
network in the grid world"). The `-thesis` scenarios spell out the thesis' configuration
and keep reproducing its failure.
"""

from __future__ import annotations

import difflib
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    field_validator,
    model_validator,
)

from app.engine.vocabulary import FiringOrder, LinkType, ResetPolicy, Strategy

Division = Literal["on", "off", "average"] | StrictBool


def _names(value: Any) -> Any:
    """A comma-separated string is accepted where a list of names is (as on the CLI)."""
    if isinstance(value, str):
        return [part.strip() for part in value.split(",") if part.strip()]
    return value


class OptionsSpec(BaseModel):
    """Strategy, selection and agent options (README "Strategies and options")."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # Selection (app.engine.network, app.engine.selection)
    reset: ResetPolicy | None = Field(
        None, description="activation reset after selection, §2.2.4.5"
    )
    commitment: StrictFloat | None = Field(
        None, ge=0, allow_inf_nan=False, description="κ: commitment bonus κ·max|a|, §4.3.3.4"
    )
    executable: list[str] | None = Field(
        None, description="explicit-link networks: the behaviours taken as executable"
    )
    # maes, tyrrell, goal_division (app.engine.spreading.maes)
    normalise: StrictBool | None = Field(
        None, description="scale activations to mean π each iteration"
    )
    conflict_rule: Literal["maes", "plain"] | None = Field(
        None, description="Maes' limited conflictor inhibition, or the plain subtraction"
    )
    divide_by_n: StrictBool | None = Field(None, description="divide inputs by N (table 2-1)")
    divide_by_m_environment: Division | None = Field(
        None, description="division by M of environment and successor input (table 2-1)"
    )
    divide_by_m_goal: Division | None = Field(
        None, description="division by M of goal and protected-goal input (table 2-1)"
    )
    divide_by_m_predecessor: Division | None = Field(
        None, description="division by M of predecessor and conflictor input (table 2-1)"
    )
    goal_count: Literal["acyclic", "full", "none"] | None = Field(
        None, description="G of MAX(M, G), eq. (4)/(5)"
    )
    backend: Literal["numpy", "python"] | None = Field(
        None,
        description="numpy: index arrays made once per behaviour set (default); "
        "python: the per-link reference loops (app.engine.arrays, spreading.maes)",
    )
    negative_activation: Literal["keep", "clamp"] | None = Field(
        None,
        description="keep (default) an activation below zero, or clamp it to zero before "
        "normalising (Maes 1989: an activation level is never negative)",
    )
    conflict_limit: Literal["pair", "link"] | None = Field(
        None,
        description="Maes' min(amount, a(y)) once per conflicting pair (default) or per "
        "conflictor link, as the paper writes it",
    )
    conflictor_n: Literal["others", "all"] | None = Field(
        None,
        description="N of a conflictor link: the other behaviours deleting p (default), or "
        "all of them, the source included (Maes' #U(p))",
    )
    # sequential, packets (app.engine.spreading.transfer, packets)
    environment_input: StrictBool | None = Field(
        None, description="true preconditions inject energy"
    )
    environment_weights: dict[str, StrictFloat] | None = Field(
        None, description="behaviour → factor ≥ 0 on its environment input"
    )
    link_order: list[LinkType] | None = Field(
        None, description="order in which predecessor, successor and conflictor links transfer"
    )
    firing: FiringOrder | None = Field(None, description="order in which behaviours fire, §4.3")
    order: list[str] | None = Field(None, description="node names of a fixed firing order")
    dfs_start: list[str] | None = Field(None, description="roots of the depth-first order")
    merge: StrictBool | None = Field(None, description="packets: merge a node's own energy, §4.3.1")
    max_packet_hops: StrictInt | None = Field(
        None, ge=0, description="packets: onward moves per iteration (work cap, 20 000)"
    )
    min_packet_energy: StrictFloat | None = Field(
        None, ge=0, allow_inf_nan=False, description="packets: smaller packets stop"
    )
    # Agent (app.agent.agent, app.agent.network_manager)
    relevance: StrictBool | None = Field(
        None, description="goal motivation scales its behaviours' environment input, §6.5.2"
    )
    graded: StrictBool | None = Field(
        None,
        description="graded observations (§6.5.2, Dorer): Near X of a found object holds to "
        "a degree 1 − w/D (w its walk, D the map's longest walk), scaling its environment "
        "input; off by default",
    )
    motivation_scale: StrictFloat | None = Field(
        None, gt=0, allow_inf_nan=False, description="the network sees a motivation m as s·m"
    )
    completion_bonus: StrictFloat | None = Field(
        None, ge=0, allow_inf_nan=False, description="λ: bonus for the goal nearest completion"
    )
    planning: StrictFloat | None = Field(
        None,
        ge=0,
        allow_inf_nan=False,
        description="w: hybrid look-ahead, w·γ·m'·2^(−k) to the k-th behaviour of each goal's "
        "plan over known behaviours (app.agent.lookahead); 0 = the pure network",
    )
    retry_planning: StrictFloat | None = Field(
        None,
        ge=0,
        allow_inf_nan=False,
        description="w_r: the look-ahead's weight for a goal retried after it failed, while "
        "planning is 0 (default 1; 0: a retried goal gets the pure network again)",
    )
    avoid_traps: StrictBool | None = Field(
        None,
        description="dead-end avoidance: never select a behaviour whose step leaves a goal "
        "taking part unreachable with the known behaviours (default true; app.agent.traps)",
    )
    stuck_window: StrictInt | None = Field(
        None,
        ge=1,
        description="W: ticks without any goal progressing that make a run stuck "
        "(default twice the map's longest shortest path, app.agent.progress)",
    )
    failure_window: StrictInt | None = Field(
        None,
        ge=0,
        description="F: ticks without progress (while tried) before a goal fails "
        "(default W; 0: goals never fail), table 3-1",
    )
    subnetwork_activation: Literal["keep", "reset"] | None = Field(
        None,
        description="a sub-network whose high-level behaviour loses selection mid-way: "
        "'keep' (default) resumes from its carried activation when the behaviour is "
        "selected again, 'reset' starts it from zero (app.agent.hierarchy)",
    )
    ontology: StrictBool | None = Field(
        None,
        description="use the scenario's and tags' ontologies (default true; false: "
        "propositions match only when spelled alike), app.agent.ontology",
    )
    start_time: str | None = Field(
        None,
        description="the simulated clock's time at tick 0, ISO-8601 with its zone "
        "(default 2019-01-01T00:00:00Z); tags' time expiries compare with it",
    )
    seconds_per_tick: StrictFloat | None = Field(
        None, gt=0, allow_inf_nan=False, description="simulated seconds per tick (default 1)"
    )

    @field_validator("start_time")
    @classmethod
    def _iso_time(cls, value: str | None) -> str | None:
        if value is not None:
            from app.agent.tags import parse_time

            parse_time(value)
        return value

    @model_validator(mode="before")
    @classmethod
    def _known_names(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = list(cls.model_fields)
            for key in data:
                if key not in cls.model_fields:
                    close = difflib.get_close_matches(str(key), known, n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise ValueError(
                        f"unknown option {key!r}{hint}; allowed: {', '.join(sorted(known))}"
                    )
        return data

    @field_validator("order", "dfs_start", "executable", "link_order", mode="before")
    @classmethod
    def _split_names(cls, value: Any) -> Any:
        return _names(value)

    @field_validator("environment_weights")
    @classmethod
    def _non_negative_weights(cls, value: dict[str, float] | None) -> dict[str, float] | None:
        for name, weight in (value or {}).items():
            if not weight >= 0:
                raise ValueError(f"environment_weights[{name!r}] must be a number >= 0")
        return value

    def as_dict(self) -> dict[str, Any]:
        """The options the scenario sets, as plain JSON values (what the engine reads)."""
        return self.model_dump(mode="json", exclude_none=True)


RECOMMENDED_STRATEGY = Strategy.PACKETS
RECOMMENDED_PARAMS: dict[str, Any] = {
    "phi": 6,
    "gamma": 9,
    "delta": 9,
    "theta": 10,
    "threshold_decay": 0.1,
    "max_iterations": 100,
}
RECOMMENDED_OPTIONS: dict[str, Any] = {
    "link_order": ["successor", "predecessor", "conflictor"],
    "merge": True,
    "reset": "all",
    "motivation_scale": 3,
    "commitment": 1.0,
    "relevance": True,
}


def with_recommended_configuration(document: dict[str, Any]) -> dict[str, Any]:
    """`document` with the recommended strategy, params and options where it names no strategy.

    Params and options it does give are laid over the recommended ones, key by key. A
    scenario that names its strategy keeps the engine's defaults for what it leaves out
    (the recommended params and options are fitted to `packets`, not to every strategy).
    """
    if "strategy" in document:
        return document
    return {
        **document,
        "strategy": RECOMMENDED_STRATEGY.value,
        "params": _laid_over(RECOMMENDED_PARAMS, document.get("params")),
        "options": _laid_over(RECOMMENDED_OPTIONS, document.get("options")),
    }


def _laid_over(recommended: dict[str, Any], given: Any) -> Any:
    if given is None:
        return dict(recommended)
    if isinstance(given, dict):
        return {**recommended, **given}
    return given  # not an object: left for validation to reject
