"""Goals: list them, change a motivation, approve, cancel, restart (§3.4, §3.5, §5.1.3)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, status

from app.store import repository
from app.web import commands
from app.web.commands import CommandNotSavedError, GoalNotFoundError
from app.web.convert import goal_view
from app.web.deps import RunnerDep, SessionDep
from app.web.runner import Runner
from app.web.schemas import GoalOut, GoalUpdate

router = APIRouter(prefix="/api/goals", tags=["goals"])


@router.get("", response_model=list[GoalOut])
def list_goals(runner: RunnerDep, session: SessionDep) -> list[dict[str, Any]]:
    """Every goal of the current run, in the order learned."""
    return [goal_view(row) for row in repository.list_goals(session, run_id=runner.run_id)]


async def _command(
    runner: Runner, goal_id: int, command: str, motivation: float | None = None
) -> dict[str, Any]:
    try:
        return await commands.goal_command(runner, goal_id, command, motivation)
    except GoalNotFoundError:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no goal with id {goal_id}") from None
    except ValueError as error:
        raise HTTPException(status.HTTP_409_CONFLICT, str(error)) from None
    except CommandNotSavedError as error:
        raise HTTPException(status.HTTP_503_SERVICE_UNAVAILABLE, str(error)) from None


@router.patch("/{goal_id}", response_model=GoalOut, responses={404: {}, 409: {}, 503: {}})
async def update_goal(goal_id: int, body: GoalUpdate, runner: RunnerDep) -> dict[str, Any]:
    """Set the goal's motivation; 0 takes it and the behaviours serving only it out of
    the network, above 0 brings a cancelled goal back with them (§3.5)."""
    return await _command(runner, goal_id, "motivation", body.motivation)


@router.post("/{goal_id}/approve", response_model=GoalOut, responses={404: {}, 409: {}, 503: {}})
async def approve_goal(goal_id: int, runner: RunnerDep) -> dict[str, Any]:
    """Let a new goal take part in the network (§3.4, figure 3-6)."""
    return await _command(runner, goal_id, "approve")


@router.post("/{goal_id}/cancel", response_model=GoalOut, responses={404: {}, 409: {}, 503: {}})
async def cancel_goal(goal_id: int, runner: RunnerDep) -> dict[str, Any]:
    """Withdraw the goal; it leaves the network with the behaviours serving only it (§3.5)."""
    return await _command(runner, goal_id, "cancel")


@router.post("/{goal_id}/restart", response_model=GoalOut, responses={404: {}, 409: {}, 503: {}})
async def restart_goal(goal_id: int, runner: RunnerDep) -> dict[str, Any]:
    """Make a completed goal active again, restoring its object's propositions (§5.1.3)."""
    return await _command(runner, goal_id, "restart")
