"""The tick history of the current run, as JSON pages or as one CSV file.

The CSV has the columns ``tick, selected, x, y`` and one ``energy:<behaviour>`` column
per behaviour that ever had an energy. Behaviour names come from tags (untrusted): a
text cell starting with ``= + - @`` (a spreadsheet formula) is prefixed with ``'``.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from typing import Annotated, Any

from fastapi import APIRouter, Query
from fastapi.responses import StreamingResponse

from app.settings import SQLITE_INT_MAX, SQLITE_INT_MIN
from app.store import repository
from app.store.models import TickRow
from app.web.deps import RunnerDep, ServiceDep, SessionDep
from app.web.schemas import HistoryItem

router = APIRouter(prefix="/api", tags=["history"])

DEFAULT_LIMIT = 500


def history_item(row: TickRow) -> dict[str, Any]:
    """A tick row as GET /api/history shows it."""
    return {
        "tick": row.tick,
        "selected": row.selected,
        "energies": row.energies,
        "position": None if row.x is None or row.y is None else [row.x, row.y],
        "goal_changes": row.goal_changes,
    }


@router.get("/history", response_model=list[HistoryItem])
def get_history(
    runner: RunnerDep,
    service: ServiceDep,
    session: SessionDep,
    after: Annotated[
        int,
        Query(ge=SQLITE_INT_MIN, le=SQLITE_INT_MAX, description="only ticks after this one"),
    ] = -1,
    limit: Annotated[
        int,
        Query(
            ge=1,
            le=SQLITE_INT_MAX,
            description="at most this many ticks (capped at history.page_limit)",
        ),
    ] = DEFAULT_LIMIT,
) -> list[dict[str, Any]]:
    """Ticks of the current run after `after`, oldest first."""
    limit = min(limit, service.settings.history.page_limit)
    rows = repository.ticks_after(session, run_id=runner.run_id, after=after, limit=limit)
    return [history_item(row) for row in rows]


def _cell(value: str | None) -> str:
    text = "" if value is None else value
    return "'" + text if text[:1] in ("=", "+", "-", "@", "\t", "\r") else text


def _csv_lines(service: ServiceDep, run_id: int) -> Iterator[str]:
    with service.sessions() as session:
        names: set[str] = set()
        for row in repository.iter_ticks(session, run_id=run_id):
            names.update(row.energies)
        columns = sorted(names)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")

        def flush() -> str:
            text = buffer.getvalue()
            buffer.seek(0)
            buffer.truncate()
            return text

        writer.writerow(["tick", "selected", "x", "y", *(_cell(f"energy:{n}") for n in columns)])
        yield flush()
        for row in repository.iter_ticks(session, run_id=run_id):
            energies = row.energies
            writer.writerow(
                [
                    row.tick,
                    _cell(row.selected),
                    "" if row.x is None else row.x,
                    "" if row.y is None else row.y,
                    *("" if energies.get(n) is None else repr(energies[n]) for n in columns),
                ]
            )
            if buffer.tell() > 64_000:
                yield flush()
        yield flush()


@router.get(
    "/history.csv",
    response_class=StreamingResponse,
    responses={200: {"content": {"text/csv": {}}, "description": "the tick history as CSV"}},
)
def get_history_csv(runner: RunnerDep, service: ServiceDep) -> StreamingResponse:
    """The whole tick history of the current run as CSV."""
    filename = f"dbn-run-{runner.run_id}-history.csv"
    return StreamingResponse(
        _csv_lines(service, runner.run_id),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )
