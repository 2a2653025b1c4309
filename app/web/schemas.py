"""Request and response models of the REST API (they make `/openapi.json`).

Requests forbid unknown fields, so a misspelt field is a 422 naming it. Motivations
and tick rates must be finite JSON numbers (``NaN``/``Infinity``, booleans and strings
such as ``"0.5"`` are rejected: strict numbers); a tick rate lies in
`MIN_TICK_RATE`..`MAX_TICK_RATE` (0.1 to 1000 per second); integers must fit the store's
signed 64-bit range.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from app.engine.vocabulary import GoalStatus
from app.settings import MAX_TICK_RATE, MIN_TICK_RATE, SQLITE_INT_MAX, SQLITE_INT_MIN


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid")


class GoalOut(BaseModel):
    """A goal: its motivation (0 to 1, shown as a percentage) and life-cycle status."""

    id: int
    name: str
    motivation: float
    status: GoalStatus
    source: str | None = Field(description="object whose wireless tag taught the goal")
    reason: str | None = Field(None, description="why the goal failed (null unless failed)")
    version: int = Field(1, description="+1 on every change; send it back as If-Match")


class GoalUpdate(_Request):
    """A new motivation for a goal; above 0 brings a cancelled goal back (§3.5)."""

    motivation: float = Field(ge=0, le=1, allow_inf_nan=False, strict=True)


class GoalApprove(_Request):
    """Optional body of an approval: the motivation the goal takes part with."""

    motivation: float | None = Field(None, ge=0, le=1, allow_inf_nan=False, strict=True)


class BehaviourOut(BaseModel):
    """A known behaviour with its lists and action, and whether it is in the network now."""

    name: str
    preconditions: list[str | dict[str, list[str]]] = Field(
        description='propositions, and OR entries {"any": [...]} (one alternative suffices)'
    )
    add: list[str]
    delete: list[str]
    action: dict[str, Any] | None
    source: str | None = Field(description="object whose wireless tag taught the behaviour")
    in_network: bool


class RunnerOut(BaseModel):
    """The runner's state and the scenarios a reset may choose."""

    tick: int
    running: bool
    scenario: str
    seed: int
    tick_rate: float
    run_id: int
    robot: str = Field(description="the robot this service drives (`dbn serve --robot`)")
    scenarios: list[str]


class RunnerUpdate(_Request):
    """A new tick rate, in ticks per second."""

    tick_rate: float = Field(ge=MIN_TICK_RATE, le=MAX_TICK_RATE, allow_inf_nan=False, strict=True)


class ResetRequest(_Request):
    """Start a new run of a scenario with a seed."""

    scenario: str = Field(min_length=1, max_length=500)
    seed: int = Field(0, ge=SQLITE_INT_MIN, le=SQLITE_INT_MAX, strict=True)


class StepOut(BaseModel):
    """The result of a single step: the tick's data, or null when the tick failed."""

    tick: dict[str, Any] | None
    runner: RunnerOut


class HistoryItem(BaseModel):
    """One tick of the history: selected behaviour, energies, robot position."""

    tick: int
    selected: str | None
    energies: dict[str, float]
    position: list[int] | None
    goal_changes: list[dict[str, Any]]


class HistoryWindow(BaseModel):
    """The last ticks as columns: one energy array per behaviour, aligned with `ticks`."""

    ticks: list[int]
    names: list[str]
    selected: list[int | None]
    energies: dict[str, list[float | None]]
    goal_changes: list[dict[str, Any]]


class RunOut(BaseModel):
    """A run of the store: robot, scenario, seed and its stored history's extent."""

    id: int
    robot: str
    scenario: str
    seed: int
    created: str
    updated: str
    first_tick: int | None = Field(description="oldest stored tick (older ones pruned)")
    last_tick: int | None
    ticks: int = Field(description="stored ticks")
    current: bool = Field(description="the run this service drives (the others are read-only)")
    origin_run_id: int | None = Field(None, description="the run it was forked from")
    origin_tick: int | None = Field(None, description="the origin's tick the fork re-decided first")
    overrides: dict[str, Any] | None = Field(
        None, description="what the fork changed: params, options, motivations"
    )


class RobotOut(BaseModel):
    """A robot of the store with its number of runs."""

    name: str
    runs: int
    current: bool = Field(description="the robot this service drives")


class TagOut(BaseModel):
    """A wireless tag read, accepted or rejected with its reason."""

    id: int
    tick: int
    object: str
    accepted: bool
    reason: str | None
    raw: Any
    warnings: list[str] = Field(
        default_factory=list,
        description="look-alike names on the tag: mixed scripts, or a name that looks like "
        "another known goal or behaviour (e.g. a Cyrillic 'а' in 'Bаke Cake')",
    )
    metadata: dict[str, Any] | None = Field(
        None,
        description="the tag's validated metadata (maker, version, expires, free keys), "
        "None when it has none (app.agent.tags.TagMetadata)",
    )


class HealthOut(BaseModel):
    """Liveness of the tick loop."""

    ok: bool
    tick: int
    last_tick_at: str | None
    error_count: int
    last_error: str | None
    running: bool
    clients: int
