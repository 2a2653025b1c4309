"""Goals: list them, change a motivation, approve, cancel, restart (§3.4, §3.5, §5.1.3).

Every goal carries a `version` (+1 on every change). `GET /api/goals/{id}` sends it as
the `ETag` (`"<version>"`) and `GET /api/goals` sends an `ETag` of the whole list. The
commands accept `If-Match: "<version>"`: when it is not the goal's current version the
answer is 412 with the current goal as the body (someone else changed it first); without
If-Match they work as before. Life cycle (409 otherwise): cancel only a new or active
goal, restart only a completed, failed or cancelled one (restarting a failed goal is the
retry), approve only a new one, optionally with a motivation.
"""

from __future__ import annotations

import hashlib
from typing import Annotated, Any

from fastapi import APIRouter, Header, HTTPException, Response, status
from fastapi.responses import JSONResponse

from app.store import repository
from app.web import commands
from app.web.commands import CommandNotSavedError, GoalNotFoundError, StaleGoalError
from app.web.convert import goal_view
from app.web.deps import RunIdDep, RunnerDep, SessionDep
from app.web.errors import ProblemError
from app.web.runner import Runner
from app.web.schemas import GoalApprove, GoalOut, GoalUpdate

router = APIRouter(prefix="/api/goals", tags=["goals"])

IfMatch = Annotated[
    str | None,
    Header(description='`"<version>"` of the goal this change is based on (412 if stale)'),
]
RESPONSES: dict[int | str, dict[str, Any]] = {
    404: {},
    409: {},
    412: {"description": "stale If-Match: a problem whose `goal` is the current goal"},
    503: {"description": "applied, but the store could not take it"},
}


def etag(version: int) -> str:
    return f'"{version}"'


def list_etag(goals: list[dict[str, Any]]) -> str:
    """A strong ETag of the list: a digest of every goal's id and version."""
    text = ",".join(f"{g['id']}:{g['version']}" for g in goals)
    return f'"{hashlib.sha256(text.encode()).hexdigest()[:16]}"'


def parse_if_match(value: str | None) -> int | None:
    """The version an If-Match names; None without one or for `*`; -1 when it names no
    version (so it matches nothing and the answer is 412)."""
    if value is None or value.strip() == "*":
        return None
    text = value.strip().removeprefix("W/").strip('"')
    return int(text) if text.isdigit() and len(text) < 12 else -1


@router.get("", response_model=list[GoalOut])
def list_goals(run_id: RunIdDep, session: SessionDep, response: Response) -> list[dict[str, Any]]:
    """Every goal of the current run (or of ``?run=``), in the order learned."""
    goals = [goal_view(row) for row in repository.list_goals(session, run_id=run_id)]
    response.headers["ETag"] = list_etag(goals)
    return goals


@router.get("/{goal_id}", response_model=GoalOut, responses={404: {}})
def get_goal(
    goal_id: int, run_id: RunIdDep, session: SessionDep, response: Response
) -> dict[str, Any]:
    """One goal; its `ETag` is its version."""
    row = repository.get_goal(session, run_id=run_id, goal_id=goal_id)
    if row is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no goal with id {goal_id}")
    response.headers["ETag"] = etag(row.version)
    return goal_view(row)


async def _command(
    runner: Runner,
    goal_id: int,
    command: str,
    if_match: str | None,
    motivation: float | None = None,
) -> Any:
    try:
        goal = await commands.goal_command(
            runner, goal_id, command, motivation, version=parse_if_match(if_match)
        )
    except GoalNotFoundError:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no goal with id {goal_id}") from None
    except StaleGoalError as error:
        raise ProblemError(
            status.HTTP_412_PRECONDITION_FAILED,
            f"goal {goal_id} is at version {error.goal['version']} now, not the one "
            "If-Match names; nothing was changed",
            kind="stale-goal",
            headers={"ETag": etag(int(error.goal["version"]))},
            goal=error.goal,
        ) from None
    except ValueError as error:
        raise HTTPException(status.HTTP_409_CONFLICT, str(error)) from None
    except CommandNotSavedError as error:
        raise HTTPException(status.HTTP_503_SERVICE_UNAVAILABLE, str(error)) from None
    return JSONResponse(goal, headers={"ETag": etag(int(goal["version"]))})


@router.patch("/{goal_id}", response_model=GoalOut, responses=RESPONSES)
async def update_goal(
    goal_id: int, body: GoalUpdate, runner: RunnerDep, if_match: IfMatch = None
) -> Any:
    """Set the goal's motivation; 0 takes it and the behaviours serving only it out of
    the network, above 0 brings a cancelled goal back with them (§3.5)."""
    return await _command(runner, goal_id, "motivation", if_match, body.motivation)


@router.post("/{goal_id}/approve", response_model=GoalOut, responses=RESPONSES)
async def approve_goal(
    goal_id: int,
    runner: RunnerDep,
    body: GoalApprove | None = None,
    if_match: IfMatch = None,
) -> Any:
    """Let a new goal take part in the network (§3.4, figure 3-6), optionally with the
    motivation a person typed (`{"motivation": x}`)."""
    motivation = body.motivation if body is not None else None
    return await _command(runner, goal_id, "approve", if_match, motivation)


@router.post("/{goal_id}/cancel", response_model=GoalOut, responses=RESPONSES)
async def cancel_goal(goal_id: int, runner: RunnerDep, if_match: IfMatch = None) -> Any:
    """Withdraw a new or active goal; it leaves the network with the behaviours serving
    only it (§3.5)."""
    return await _command(runner, goal_id, "cancel", if_match)


@router.post("/{goal_id}/restart", response_model=GoalOut, responses=RESPONSES)
async def restart_goal(goal_id: int, runner: RunnerDep, if_match: IfMatch = None) -> Any:
    """Make a completed, failed or cancelled goal active again, restoring its object's
    propositions (§5.1.3); for a failed goal this is the retry."""
    return await _command(runner, goal_id, "restart", if_match)
