"""What-if, the motivation a behaviour needs, fork, and the runs to compare.

``POST /api/whatif`` decides a tick (default: the current agent's next one) on a copy
with a change and answers in the shape of ``GET /api/ticks/{tick}``;
``POST /api/whatif/motivation`` searches the motivation a goal needs for a behaviour to
win; ``POST /api/runs/fork`` starts a new run from a past tick with a change and makes it
the current one (``GET /api/runs`` lists the runs with their origins).
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException
from pydantic import BaseModel, ConfigDict, Field

from app.settings import SQLITE_INT_MAX
from app.web import whatif
from app.web.deps import RunnerDep, ServiceDep

router = APIRouter(prefix="/api", tags=["what-if"])

Tick = Annotated[int, Field(ge=1, le=SQLITE_INT_MAX, description="a stored tick of the run")]
Motivations = Annotated[
    dict[Annotated[str, Field(max_length=500)], Annotated[float, Field(ge=0, le=1)]],
    Field(max_length=200, description="goal name → motivation (0 to 1)"),
]


class _Change(BaseModel):
    model_config = ConfigDict(extra="forbid")

    motivations: Motivations = Field(default_factory=dict)
    params: dict[str, Any] = Field(default_factory=dict, description='e.g. {"theta": 12}')
    options: dict[str, Any] = Field(default_factory=dict, description="scenario options")

    def change(self) -> whatif.Change:
        return whatif.Change(self.motivations, self.params, self.options)


class WhatIfIn(_Change):
    """A change to decide a tick with; without `tick`, the current agent's next tick."""

    tick: Tick | None = None


class MotivationIn(BaseModel):
    """Which motivation of `goal` makes `behaviour` win (at `tick`, or the next tick)?"""

    model_config = ConfigDict(extra="forbid")

    goal: str = Field(max_length=500)
    behaviour: str = Field(max_length=500)
    tick: Tick | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    options: dict[str, Any] = Field(default_factory=dict)


class ForkIn(_Change):
    """Start a new run from the state before `tick`, with the change."""

    tick: Tick


async def _state(service: ServiceDep, tick: int | None) -> whatif.State:
    try:
        return await whatif.state_of(service, tick)
    except whatif.NotRebuildableError as error:
        raise HTTPException(404, str(error)) from None


async def _off_loop(function: Any, *args: Any) -> Any:
    try:
        return await asyncio.to_thread(function, *args)
    except whatif.WhatIfError as error:
        raise HTTPException(422, str(error)) from None
    except whatif.NotRebuildableError as error:
        raise HTTPException(404, str(error)) from None


@router.post("/whatif")
async def post_whatif(body: WhatIfIn, service: ServiceDep) -> dict[str, Any]:
    """The tick decided on a copy with the change; the run is not touched."""
    state = await _state(service, body.tick)
    result: dict[str, Any] = await _off_loop(whatif.decide, service, state, body.change())
    return result


@router.post("/whatif/motivation")
async def post_whatif_motivation(body: MotivationIn, service: ServiceDep) -> dict[str, Any]:
    """The smallest motivation of the goal in [0, 1] at which the behaviour wins, or
    "never" (scan, then bisection; see `method` in the answer)."""
    state = await _state(service, body.tick)
    change = whatif.Change({}, body.params, body.options)
    result: dict[str, Any] = await _off_loop(
        whatif.needed_motivation, service, state, body.goal, body.behaviour, change
    )
    return result


@router.post("/runs/fork")
async def post_fork(body: ForkIn, service: ServiceDep, runner: RunnerDep) -> dict[str, Any]:
    """A new run from the state before `tick` with the change; it becomes the current run."""
    state = await _state(service, body.tick)
    change = body.change()
    await _off_loop(whatif.changed_agent, service, state, change)  # 422 before writing
    adopted = await runner.recorder.run(lambda: whatif.fork_run(service, state, change))
    async with runner.lock:
        runner.adopt(adopted)
        runner.publisher.runner_changed()
    await runner.publisher.snapshot_to_all()
    return {**runner.status(), "origin_run_id": state.run_id, "origin_tick": state.tick}
