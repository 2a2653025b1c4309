"""The runs and robots of the store (several robots may share one store, `--robot`).

``GET /api/runs`` lists runs newest first, with the extent of each one's stored history
and whether it is the run this service drives (`current`); a past run is read through the
read routes with ``?run=ID`` (goals, tags, history). Paging as in ``/api/history``: when
more runs follow, ``Link: </api/runs?before=ID&limit=M>; rel="next"`` and
``X-Next-Cursor: ID``. ``GET /api/robots`` lists the store's robots with their run counts.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, Response

from app.settings import ROBOT_PATTERN, SQLITE_INT_MAX
from app.store import repository
from app.web.deps import RunnerDep, SessionDep
from app.web.routes.history import NEXT_CURSOR_HEADER
from app.web.schemas import RobotOut, RunOut

router = APIRouter(prefix="/api", tags=["runs"])


@router.get("/runs", response_model=list[RunOut])
def list_runs(
    request: Request,
    response: Response,
    *,
    runner: RunnerDep,
    session: SessionDep,
    robot: Annotated[
        str | None, Query(pattern=ROBOT_PATTERN, description="only this robot's runs")
    ] = None,
    before: Annotated[
        int | None, Query(ge=1, le=SQLITE_INT_MAX, description="only runs with a smaller id")
    ] = None,
    limit: Annotated[int, Query(ge=1, le=1_000, description="at most this many runs")] = 100,
) -> list[dict[str, Any]]:
    """The store's runs, newest first."""
    runs = repository.list_runs(session, robot=robot, before=before, limit=limit + 1)
    if len(runs) > limit:
        runs = runs[:limit]
        following = request.url.include_query_params(before=runs[-1].id, limit=limit)
        response.headers["Link"] = f'<{following.path}?{following.query}>; rel="next"'
        response.headers[NEXT_CURSOR_HEADER] = str(runs[-1].id)
    return [
        {
            "id": run.id,
            "robot": run.robot,
            "scenario": run.scenario,
            "seed": run.seed,
            "created": run.created.isoformat(),
            "updated": run.updated.isoformat(),
            "first_tick": run.first_tick,
            "last_tick": run.last_tick,
            "ticks": run.ticks,
            "current": run.id == runner.run_id,
            "origin_run_id": run.origin_run_id,
            "origin_tick": run.origin_tick,
            "overrides": run.overrides,
        }
        for run in runs
    ]


@router.get("/robots", response_model=list[RobotOut])
def list_robots(runner: RunnerDep, session: SessionDep) -> list[dict[str, Any]]:
    """The store's robots by name, with their number of runs; `current` marks this
    service's robot (listed also before its first run is written)."""
    robots = dict(repository.list_robots(session))
    robots.setdefault(runner.settings.robot, 0)
    return [
        {"name": name, "runs": count, "current": name == runner.settings.robot}
        for name, count in sorted(robots.items())
    ]
