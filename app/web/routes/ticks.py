"""Decision records of stored ticks: ``GET /api/ticks/{tick}`` and its iterations.

``GET /api/ticks/{tick}?run=ID`` gives the record of a stored tick of the current run (or
of run ID) in the shape of `app.web.decisions.expand`, the same after the run has moved
on and after a restart: read from the store when the tick was stored with its record
(``history.store_records``), else recomputed by replay from the newest kept snapshot
before it and kept in memory for the next requests (`app.web.past.replayed_record`:
identical to the stored answer; 409 when the replay does not make the stored tick). ``GET
/api/ticks/{tick}/iterations`` gives the spreading iteration by iteration up to the
selection: it is not stored but recomputed, deterministically, by rebuilding the agent
before the tick from the newest kept snapshot and the command log and deciding the tick
again (`app.web.past`); the answer says which snapshot it started from and whether the
replayed decision matches the stored one.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Path, Query

from app.settings import SQLITE_INT_MAX
from app.store import repository
from app.store.models import Run
from app.web.decisions import expand
from app.web.deps import RunnerDep, ServiceDep, ServiceState, SessionDep
from app.web.past import (
    NotRebuildableError,
    ReplayDivergedError,
    iterations_of,
    not_made,
    replayed_record,
)

router = APIRouter(prefix="/api", tags=["ticks"])

TickPath = Annotated[int, Path(ge=0, le=SQLITE_INT_MAX, description="the tick number")]
RunQuery = Annotated[
    int | None,
    Query(ge=1, le=SQLITE_INT_MAX, description="a run id (default: the current run)"),
]


def chosen_run(session: SessionDep, runner: RunnerDep, run: int | None) -> Run:
    """The run asked for (404 when there is none with that id)."""
    row = repository.get_run(session, run_id=runner.run_id if run is None else run)
    if row is None:
        raise HTTPException(404, f"no run {run}")
    return row


def stored_tick(
    session: SessionDep, run: Run, tick: int, service: ServiceState | None = None
) -> dict[str, Any]:
    """The stored tick in the API's shape, or 404 saying which ticks are stored; a tick
    stored without its record gets it recomputed by replay when `service` is given
    (404 when it cannot be, 409 when the replay does not make the stored tick)."""
    row = repository.get_tick(session, run_id=run.id, tick=tick)
    if row is None:
        if service is not None:
            raise HTTPException(404, not_made(service, session, run.id, tick))
        oldest, newest = repository.tick_range(session, run_id=run.id)
        stored = "none yet" if oldest is None else f"{oldest} to {newest}"
        raise HTTPException(404, f"tick {tick} is not stored in run {run.id} (stored: {stored})")
    if row.record is None:
        if service is None:
            raise HTTPException(
                404, f"tick {tick} of run {run.id} was stored without a decision record"
            )
        try:
            return replayed_record(service, run.id, tick)
        except ReplayDivergedError as error:
            raise HTTPException(409, str(error)) from None
        except NotRebuildableError as error:
            raise HTTPException(404, str(error)) from None
    refs = dict(row.record.get("refs", {}))
    found = repository.structures(session, refs.values())
    structures = {kind: found[i].data for kind, i in refs.items() if i in found}
    return expand(row.tick, row.energies, row.record, structures)


@router.get("/ticks/{tick}")
def get_tick(
    tick: TickPath,
    session: SessionDep,
    runner: RunnerDep,
    service: ServiceDep,
    run: RunQuery = None,
) -> dict[str, Any]:
    """Why the tick's behaviour won: every behaviour's energy split by source, executable,
    bonus; threshold, iterations, runner-up, margin, reason; the network, world and
    goals of that tick."""
    return stored_tick(session, chosen_run(session, runner, run), tick, service)


@router.get("/ticks/{tick}/iterations")
async def get_tick_iterations(
    tick: TickPath, service: ServiceDep, runner: RunnerDep, run: RunQuery = None
) -> dict[str, Any]:
    """The spreading of the tick iteration by iteration up to θ, recomputed by replay."""
    run_id = runner.run_id if run is None else run
    try:
        return await asyncio.to_thread(iterations_of, service, run_id, tick)
    except NotRebuildableError as error:
        raise HTTPException(404, str(error)) from None
