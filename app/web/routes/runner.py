"""Runner control: status, pause, resume, single step, reset, tick rate."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.exceptions import RequestValidationError

from app.web import commands
from app.web.commands import ScenarioNotAllowedError
from app.web.deps import RunnerDep
from app.web.runner import Runner
from app.web.schemas import ResetRequest, RunnerOut, RunnerUpdate, StepOut

router = APIRouter(prefix="/api/runner", tags=["runner"])


def _status(runner: Runner) -> dict[str, Any]:
    return {**runner.status(), "scenarios": runner.scenarios()}


@router.get("", response_model=RunnerOut)
def get_runner(runner: RunnerDep) -> dict[str, Any]:
    """Tick, running or paused, scenario, seed, tick rate and the scenarios available."""
    return _status(runner)


@router.patch("", response_model=RunnerOut)
async def update_runner(body: RunnerUpdate, runner: RunnerDep) -> dict[str, Any]:
    """Change the tick rate (ticks per second)."""
    await commands.set_tick_rate(runner, body.tick_rate)
    return _status(runner)


@router.post("/pause", response_model=RunnerOut)
async def pause(runner: RunnerDep) -> dict[str, Any]:
    """Stop ticking."""
    await commands.pause(runner)
    return _status(runner)


@router.post("/resume", response_model=RunnerOut)
async def resume(runner: RunnerDep) -> dict[str, Any]:
    """Tick again at the tick rate."""
    await commands.resume(runner)
    return _status(runner)


@router.post("/step", response_model=StepOut)
async def step(runner: RunnerDep) -> dict[str, Any]:
    """Run exactly one tick now (normally while paused)."""
    tick = await commands.step(runner)
    return {"tick": tick, "runner": _status(runner)}


@router.post("/reset", response_model=RunnerOut)
async def reset(body: ResetRequest, runner: RunnerDep) -> dict[str, Any]:
    """Start a new run of a built-in (or the configured) scenario with a seed."""
    try:
        await commands.reset(runner, body.scenario, body.seed)
    except (ScenarioNotAllowedError, FileNotFoundError, ValueError) as error:
        raise RequestValidationError(
            [
                {
                    "type": "value_error",
                    "loc": ("body", "scenario"),
                    "msg": str(error),
                    "input": body.scenario,
                }
            ]
        ) from None
    return _status(runner)
