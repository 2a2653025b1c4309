"""Breakpoints, force and forbid (`app.web.control`; kinds in `app.agent.breakpoints`).

- ``GET /api/control``: what is forced and forbidden (ticks left), the breakpoints and
  the last breakpoint hit of the run;
- ``GET /api/breakpoints``, ``POST /api/breakpoints`` (201; a body of one of the kinds,
  validated: 422 names the field), ``DELETE /api/breakpoints/{id}`` (404 if none);
- ``POST /api/behaviours/{name}/force {"ticks": N}``, ``/forbid {"ticks": N}``,
  ``/release {}`` (404: it is neither forced nor forbidden). A behaviour the robot has
  not learned yet may be named (behaviours are learned during the run): the force or ban
  holds from when it is learned, for the ticks left.

Every command answers once it is journalled (503 if the store could not take it).
"""

from __future__ import annotations

import json
from typing import Annotated, Any

from fastapi import APIRouter, Body, HTTPException, status
from pydantic import BaseModel, ConfigDict, Field

from app.agent.breakpoints import BreakpointSpec
from app.agent.control import MAX_TICKS
from app.web.control import ControlNotSavedError, NoControlError
from app.web.deps import RunnerDep
from app.web.runner import Runner

router = APIRouter(prefix="/api", tags=["control"])

EmptyBody = Annotated[dict[str, Any] | None, Body()]

RESPONSES: dict[int | str, dict[str, Any]] = {
    404: {},
    409: {"description": "this run's agent offers no control"},
    503: {"description": "applied, but the store could not take it"},
}


class Ticks(BaseModel):
    """How many ticks a force or a ban lasts."""

    model_config = ConfigDict(extra="forbid")
    ticks: int = Field(ge=1, le=MAX_TICKS, strict=True)


class Left(BaseModel):
    behaviour: str
    ticks: int = Field(description="ticks left")


class BreakpointOut(BaseModel):
    """A breakpoint: its id, its kind and fields, and how often it fired."""

    model_config = ConfigDict(extra="allow")
    id: int
    kind: str
    hits: int


class HitOut(BaseModel):
    id: int
    kind: str
    tick: int
    reason: str
    running: bool


class ControlOut(BaseModel):
    forced: list[Left]
    forbidden: list[Left]
    breakpoints: list[BreakpointOut]
    last_hit: HitOut | None = None


async def _run(runner: Runner, command: str, subject: str, number: float | None = None) -> Any:
    try:
        return await runner.control.command(command, subject, number)
    except NoControlError as error:
        raise HTTPException(status.HTTP_409_CONFLICT, str(error)) from None
    except ControlNotSavedError as error:
        raise HTTPException(status.HTTP_503_SERVICE_UNAVAILABLE, str(error)) from None


async def _view(runner: Runner) -> dict[str, Any]:
    try:
        return await runner.control.view()
    except NoControlError as error:
        raise HTTPException(status.HTTP_409_CONFLICT, str(error)) from None


@router.get("/control", response_model=ControlOut, responses=RESPONSES)
async def get_control(runner: RunnerDep) -> dict[str, Any]:
    """Forced and forbidden behaviours (ticks left), breakpoints, the last hit."""
    return await _view(runner)


@router.get("/breakpoints", response_model=list[BreakpointOut], responses=RESPONSES)
async def list_breakpoints(runner: RunnerDep) -> list[dict[str, Any]]:
    """The run's breakpoints, in the order added."""
    return list((await _view(runner))["breakpoints"])


@router.post(
    "/breakpoints",
    response_model=BreakpointOut,
    status_code=status.HTTP_201_CREATED,
    responses=RESPONSES,
)
async def add_breakpoint(spec: BreakpointSpec, runner: RunnerDep) -> dict[str, Any]:
    """Pause the run when the condition holds after a tick (kinds: `app.agent.breakpoints`;
    behaviour and goal names may name what is not learned yet)."""
    text = json.dumps(spec.model_dump(), ensure_ascii=False, separators=(",", ":"))
    try:
        added: dict[str, Any] = await _run(runner, "breakpoint", text)
    except ValueError as error:  # too many breakpoints
        raise HTTPException(status.HTTP_409_CONFLICT, str(error)) from None
    return added


@router.delete("/breakpoints/{breakpoint_id}", response_model=BreakpointOut, responses=RESPONSES)
async def remove_breakpoint(breakpoint_id: int, runner: RunnerDep) -> dict[str, Any]:
    """Remove a breakpoint; answers with it."""
    try:
        removed: dict[str, Any] = await _run(runner, "unbreakpoint", str(breakpoint_id))
    except KeyError:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no breakpoint {breakpoint_id}") from None
    return removed


async def _behaviour(runner: Runner, command: str, name: str, ticks: int | None) -> dict[str, Any]:
    try:
        await _run(runner, command, name, None if ticks is None else float(ticks))
    except KeyError:
        detail = f"behaviour {name!r} is neither forced nor forbidden"
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail) from None
    except ValueError as error:
        raise HTTPException(status.HTTP_422_UNPROCESSABLE_CONTENT, str(error)) from None
    return await _view(runner)


@router.post("/behaviours/{name:path}/force", response_model=ControlOut, responses=RESPONSES)
async def force(name: str, body: Ticks, runner: RunnerDep) -> dict[str, Any]:
    """Select the behaviour whenever it is executable for the next `ticks` ticks (one
    behaviour at a time; a ban on it ends)."""
    return await _behaviour(runner, "force", name, body.ticks)


@router.post("/behaviours/{name:path}/forbid", response_model=ControlOut, responses=RESPONSES)
async def forbid(name: str, body: Ticks, runner: RunnerDep) -> dict[str, Any]:
    """Never select the behaviour in the next `ticks` ticks (a force of it ends)."""
    return await _behaviour(runner, "forbid", name, body.ticks)


@router.post("/behaviours/{name:path}/release", response_model=ControlOut, responses=RESPONSES)
async def release(name: str, runner: RunnerDep, _body: EmptyBody = None) -> dict[str, Any]:
    """End the behaviour's force or ban now."""
    return await _behaviour(runner, "release", name, None)
