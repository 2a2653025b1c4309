"""The tick history of the current run (or of any stored run, ``?run=``), as JSON pages or
as one CSV file.

``GET /api/history?after=N&limit=M`` pages through the ticks after N. The body stays a
plain list (existing clients keep working); when more ticks follow the page, the answer
carries the next page's address as ``Link: </api/history?after=T&limit=M>; rel="next"``
(RFC 8288) and its cursor as ``X-Next-Cursor: T``, T the page's last tick (the cursor is
the ``after`` of the next page). Without them the page reached the newest stored tick; a
live run's later ticks are read with ``after`` = the last tick seen.

``GET /api/history/window?last=N`` gives the last N ticks in columns (one array per
behaviour, names once), about a third of the JSON of the same ticks as items: what the
Charts page loads.

The CSV has the columns ``tick, selected, x, y`` and one ``energy:<behaviour>`` column
per behaviour that ever had an energy. Behaviour names come from tags (untrusted): a
text cell starting with ``= + - @`` (a spreadsheet formula) is prefixed with ``'``.
"""

from __future__ import annotations

import csv
import io
import operator
from collections.abc import Iterator, Sequence
from typing import Annotated, Any

import orjson
from fastapi import APIRouter, Query, Request, Response
from fastapi.responses import StreamingResponse

from app.settings import SQLITE_INT_MAX, SQLITE_INT_MIN
from app.store import repository
from app.store.models import TickRow
from app.web.deps import RunIdDep, ServiceDep, SessionDep
from app.web.schemas import HistoryItem, HistoryWindow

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


NEXT_CURSOR_HEADER = "X-Next-Cursor"


@router.get(
    "/history",
    response_model=list[HistoryItem],
    responses={
        200: {
            "headers": {
                "Link": {
                    "description": 'the next page, `<…?after=T&limit=M>; rel="next"`, when '
                    "more ticks follow",
                    "schema": {"type": "string"},
                },
                NEXT_CURSOR_HEADER: {
                    "description": "the next page's `after` (this page's last tick)",
                    "schema": {"type": "integer"},
                },
            }
        }
    },
)
def get_history(
    request: Request,
    response: Response,
    *,
    run_id: RunIdDep,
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
    """Ticks of the run after `after`, oldest first; `Link` / `X-Next-Cursor` name the
    next page when there is one."""
    limit = min(limit, service.settings.history.page_limit)
    rows = repository.ticks_after(session, run_id=run_id, after=after, limit=limit + 1)
    if len(rows) > limit:
        rows = rows[:limit]
        cursor = rows[-1].tick
        following = request.url.include_query_params(after=cursor, limit=limit)
        response.headers["Link"] = f'<{following.path}?{following.query}>; rel="next"'
        response.headers[NEXT_CURSOR_HEADER] = str(cursor)
    return [history_item(row) for row in rows]


def history_window(rows: Sequence[Any]) -> dict[str, Any]:
    """Ticks as columns: ``energies[name][i]`` is the energy of `name` at ``ticks[i]``
    (null when it was not in the network), ``selected[i]`` an index into ``names`` or null.

    Names are in order of first appearance (behaviours' energies, then the selected one,
    tick by tick). Consecutive ticks mostly share one set of behaviours, so a tick's names
    are looked at only when its set differs from the tick before's, and the columns are
    the transpose of one itemgetter row per tick: the Charts page waits for this (issue 9,
    item 7).
    """
    names: dict[str, int] = {}
    energies = [row.energies for row in rows]
    last_keys: Any = None
    for row, values in zip(rows, energies, strict=True):
        keys = values.keys()
        if keys != last_keys:
            for name in keys:
                names.setdefault(name, len(names))
            last_keys = keys
        if row.selected is not None and row.selected not in names:
            names[row.selected] = len(names)
    order = list(names)
    table: list[tuple[float | None, ...]] = []
    if order:
        # One C-level look-up of every name per tick; a tick missing one of them (its
        # behaviour was not in the network then) gets None there.
        every = operator.itemgetter(*order, *order[:1])  # a tuple even for one name
        for values in energies:
            try:
                table.append(every(values))
            except KeyError:
                table.append(tuple(values.get(name) for name in order))
    columns: dict[str, list[float | None]] = {}
    for name, column in zip(order, zip(*table, strict=False), strict=False):
        if column.count(None) != len(column):
            columns[name] = list(column)
    return {
        "ticks": [row.tick for row in rows],
        "names": list(names),
        "selected": [None if row.selected is None else names[row.selected] for row in rows],
        "energies": columns,
        "goal_changes": [
            {**change, "tick": change.get("tick", row.tick)}
            for row in rows
            if row.goal_changes
            for change in row.goal_changes
        ],
    }


@router.get("/history/window", response_model=HistoryWindow)
def get_history_window(
    run_id: RunIdDep,
    service: ServiceDep,
    session: SessionDep,
    last: Annotated[
        int, Query(ge=1, description="the last this many ticks (capped at history.page_limit)")
    ] = DEFAULT_LIMIT,
) -> Response:
    """The last `last` ticks of the current run (or of ``?run=``, the compare view) as
    columns, oldest first.

    Encoded here rather than through the response model (which stays the documented
    shape): checking and converting 100 000 energies again took as long as reading them,
    on the request the Charts page waits for (issue 9, item 7); orjson writes the same
    JSON as ``json.dumps`` (shortest float repr) in a tenth of the time.
    """
    last = min(last, service.settings.history.page_limit)
    rows = repository.last_tick_columns(session, run_id=run_id, count=last)
    window = history_window(rows)
    return Response(orjson.dumps(window), media_type="application/json")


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
def get_history_csv(run_id: RunIdDep, service: ServiceDep) -> StreamingResponse:
    """The whole tick history of the run as CSV."""
    filename = f"dbn-run-{run_id}-history.csv"
    return StreamingResponse(
        _csv_lines(service, run_id),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )
