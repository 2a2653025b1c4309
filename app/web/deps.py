"""Typed application state and the `Annotated` dependencies the routes take."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, HTTPException, Query, Request, status
from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker

from app.settings import SQLITE_INT_MAX, Settings
from app.store import repository
from app.web.broadcaster import Broadcaster
from app.web.runner import Runner


@dataclass
class ServiceState:
    """What the lifespan builds and the routes use, kept on ``app.state.service``."""

    settings: Settings
    engine: Engine
    sessions: sessionmaker[Session]
    broadcaster: Broadcaster
    runner: Runner


def get_service(request: Request) -> ServiceState:
    service = getattr(request.app.state, "service", None)
    if not isinstance(service, ServiceState):
        raise RuntimeError("the service is not running (lifespan not started)")
    return service


ServiceDep = Annotated[ServiceState, Depends(get_service)]


def get_runner(service: ServiceDep) -> Runner:
    return service.runner


def get_session(service: ServiceDep) -> Iterator[Session]:
    with service.sessions() as session:
        yield session


RunnerDep = Annotated[Runner, Depends(get_runner)]
SessionDep = Annotated[Session, Depends(get_session)]


def get_run_id(
    runner: RunnerDep,
    session: SessionDep,
    run: Annotated[
        int | None,
        Query(
            ge=1,
            le=SQLITE_INT_MAX,
            description="a run of the store (GET /api/runs), read-only; default: the current run",
        ),
    ] = None,
) -> int:
    """The run a read route shows: ``?run=`` (404 if the store has no such run) or the
    current one."""
    if run is None or run == runner.run_id:
        return runner.run_id
    if repository.get_run(session, run_id=run) is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no run with id {run}")
    return run


RunIdDep = Annotated[int, Depends(get_run_id)]
"""The run id of a read route (see `get_run_id`)."""
