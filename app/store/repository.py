"""Repository functions: every read and write of the store goes through here.

They take a `Session` and keyword arguments and leave committing to the caller, so the
tick loop writes one tick (history row, tags, goals, now and then the run snapshot) in one
transaction.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import Any, NamedTuple

import orjson
from sqlalchemy import Text, bindparam, delete, func, insert, select, type_coerce, update
from sqlalchemy.orm import Session

from app.engine.vocabulary import GoalStatus
from app.store.models import (
    DEFAULT_ROBOT,
    BehaviourRow,
    CommandLogRow,
    CommandRow,
    GoalRow,
    Run,
    SnapshotRow,
    StructureRow,
    TagRead,
    TickRow,
    utcnow,
)


@dataclass(frozen=True)
class GoalRecord:
    """A goal as the agent reports it, to be mirrored in the store."""

    name: str
    motivation: float
    status: GoalStatus
    source_tag: str | None = None
    reason: str | None = None
    version: int = 1


@dataclass(frozen=True)
class BehaviourRecord:
    """A behaviour as the agent reports it, to be mirrored in the store."""

    name: str
    preconditions: list[Any]
    """Propositions and OR entries ``{"any": [...]}``."""
    add: list[str]
    delete: list[str]
    action: dict[str, Any] | None = None
    source_tag: str | None = None


@dataclass(frozen=True)
class TagRecord:
    """A tag read at a tick; `accepted` False carries the reason it was rejected."""

    object: str
    raw: Any
    accepted: bool
    reason: str | None = None


# --- runs -------------------------------------------------------------------------


def latest_run(session: Session, *, robot: str = DEFAULT_ROBOT) -> Run | None:
    """The robot's most recently created run, the one a restarted service continues."""
    query = select(Run).where(Run.robot == robot).order_by(Run.id.desc()).limit(1)
    return session.scalars(query).first()


def get_run(session: Session, *, run_id: int) -> Run | None:
    """The run with this id, or None."""
    return session.get(Run, run_id)


@dataclass(frozen=True)
class RunSummary:
    """A run as the runs list shows it: no snapshot, its stored history's extent."""

    id: int
    robot: str
    scenario: str
    seed: int
    created: datetime
    updated: datetime
    first_tick: int | None
    last_tick: int | None
    ticks: int
    origin_run_id: int | None = None
    origin_tick: int | None = None
    overrides: dict[str, Any] | None = None


def list_runs(
    session: Session, *, robot: str | None = None, before: int | None = None, limit: int = 100
) -> list[RunSummary]:
    """Runs newest first (of one robot, or all), at most `limit`, with ids below
    `before`; each with the first and last tick of its stored history."""
    history = (
        select(
            TickRow.run_id,
            func.min(TickRow.tick).label("first"),
            func.max(TickRow.tick).label("last"),
            func.count().label("tick_count"),
        )
        .group_by(TickRow.run_id)
        .subquery()
    )
    query = (
        select(
            Run.id,
            Run.robot,
            Run.scenario,
            Run.seed,
            Run.created,
            Run.updated,
            history.c.first,
            history.c.last,
            history.c.tick_count,
            Run.origin_run_id,
            Run.origin_tick,
            Run.overrides,
        )
        .outerjoin(history, history.c.run_id == Run.id)
        .order_by(Run.id.desc())
        .limit(limit)
    )
    if robot is not None:
        query = query.where(Run.robot == robot)
    if before is not None:
        query = query.where(Run.id < before)
    return [
        RunSummary(
            id=row.id,
            robot=row.robot,
            scenario=row.scenario,
            seed=row.seed,
            created=row.created,
            updated=row.updated,
            first_tick=row.first,
            last_tick=row.last,
            ticks=int(row.tick_count or 0),
            origin_run_id=row.origin_run_id,
            origin_tick=row.origin_tick,
            overrides=row.overrides,
        )
        for row in session.execute(query)
    ]


def list_robots(session: Session) -> list[tuple[str, int]]:
    """Every robot of the store with its number of runs, by name."""
    query = select(Run.robot, func.count()).group_by(Run.robot).order_by(Run.robot)
    return [(robot, int(count)) for robot, count in session.execute(query)]


def create_run(
    session: Session,
    *,
    scenario: str,
    seed: int,
    require_approval: bool | None,
    snapshot: dict[str, Any] | None,
    tick: int = 0,
    origin_run_id: int | None = None,
    origin_tick: int | None = None,
    overrides: dict[str, Any] | None = None,
    robot: str = DEFAULT_ROBOT,
) -> Run:
    """A new run of `robot` at `tick` (0, or the tick a fork starts after), its snapshot
    kept."""
    run = Run(
        robot=robot,
        scenario=scenario,
        seed=seed,
        require_approval=require_approval,
        tick=tick,
        snapshot=snapshot,
        origin_run_id=origin_run_id,
        origin_tick=origin_tick,
        overrides=overrides,
    )
    session.add(run)
    session.flush()
    if snapshot is not None:
        keep_snapshot(session, run_id=run.id, tick=tick, snapshot=snapshot)
    return run


_RUNS = Run.metadata.tables[Run.__tablename__]
_SNAPSHOTS = Run.metadata.tables[SnapshotRow.__tablename__]
_JOURNAL = Run.metadata.tables[CommandRow.__tablename__]
_LOG = Run.metadata.tables[CommandLogRow.__tablename__]
_SAVE_RUN = (
    update(_RUNS)
    .where(_RUNS.c.id == bindparam("run_id"))
    .values(tick=bindparam("b_tick"), snapshot=bindparam("b_snapshot"), updated=bindparam("b_at"))
)
_EMPTY_JOURNAL = delete(_JOURNAL).where(_JOURNAL.c.run_id == bindparam("run_id"))
_LAST_LOGGED = select(func.max(_LOG.c.id)).where(_LOG.c.run_id == bindparam("run_id"))
_KEEP_SNAPSHOT = insert(_SNAPSHOTS)
"""Core statements, built once, for what every `snapshot_every` ticks writes (the ORM's
statement building and bookkeeping cost several times the SQLite work)."""


def save_snapshot(session: Session, *, run_id: int, tick: int, snapshot: dict[str, Any]) -> None:
    """Record the agent's state after `tick`, from which a restart continues, and empty
    the run's command journal (the snapshot includes every command written before it)."""
    connection = session.connection()
    connection.execute(
        _SAVE_RUN, {"run_id": run_id, "b_tick": tick, "b_snapshot": snapshot, "b_at": utcnow()}
    )
    connection.execute(_EMPTY_JOURNAL, {"run_id": run_id})
    keep_snapshot(session, run_id=run_id, tick=tick, snapshot=snapshot)


def keep_snapshot(session: Session, *, run_id: int, tick: int, snapshot: dict[str, Any]) -> None:
    """Keep a copy of the snapshot of `tick` with the command log it includes."""
    connection = session.connection()
    through = connection.scalar(_LAST_LOGGED, {"run_id": run_id})
    connection.execute(
        _KEEP_SNAPSHOT,
        {
            "run_id": run_id,
            "tick": tick,
            "commands_through": through or 0,
            "snapshot": snapshot,
            "created": utcnow(),
        },
    )


def snapshot_before(session: Session, *, run_id: int, tick: int) -> SnapshotRow | None:
    """The newest kept snapshot of the run taken at or before `tick`."""
    query = (
        select(SnapshotRow)
        .where(SnapshotRow.run_id == run_id, SnapshotRow.tick <= tick)
        .order_by(SnapshotRow.tick.desc(), SnapshotRow.id.desc())
        .limit(1)
    )
    return session.scalars(query).first()


def next_snapshot_tick(session: Session, *, run_id: int, after: int) -> int | None:
    """The tick of the oldest kept snapshot of the run taken after tick `after`."""
    query = select(func.min(SnapshotRow.tick)).where(
        SnapshotRow.run_id == run_id, SnapshotRow.tick > after
    )
    found = session.scalar(query)
    return None if found is None else int(found)


def prune_snapshots(session: Session, *, run_id: int, before: int) -> None:
    """Delete the kept snapshots no longer needed to rebuild ticks from `before` on
    (every one older than the newest taken at or before it)."""
    base = snapshot_before(session, run_id=run_id, tick=before)
    if base is not None:
        session.execute(
            delete(SnapshotRow).where(SnapshotRow.run_id == run_id, SnapshotRow.id < base.id)
        )


def command_log(session: Session, *, run_id: int, after_id: int) -> list[CommandLogRow]:
    """The run's logged commands with an id above `after_id`, in the order applied."""
    query = (
        select(CommandLogRow)
        .where(CommandLogRow.run_id == run_id, CommandLogRow.id > after_id)
        .order_by(CommandLogRow.id)
    )
    return list(session.scalars(query))


# --- the command journal ------------------------------------------------------------


def add_command(
    session: Session,
    *,
    run_id: int,
    tick: int,
    command: str,
    goal: str,
    motivation: float | None,
) -> None:
    """Journal a goal command applied after `tick` (until the next snapshot), and log
    it for good (`command_log`)."""
    values = {
        "run_id": run_id,
        "tick": tick,
        "command": command,
        "goal": goal,
        "motivation": motivation,
        "created": utcnow(),
    }
    session.execute(insert(CommandRow).values(**values))
    session.execute(insert(CommandLogRow).values(**values))


def journal(session: Session, *, run_id: int) -> list[CommandRow]:
    """The run's commands since its snapshot, in the order they were applied."""
    query = select(CommandRow).where(CommandRow.run_id == run_id).order_by(CommandRow.id)
    return list(session.scalars(query))


def last_tick(session: Session, *, run_id: int) -> int | None:
    """The newest tick in the run's history, or None."""
    return session.scalar(select(func.max(TickRow.tick)).where(TickRow.run_id == run_id))


# --- ticks ------------------------------------------------------------------------


def add_tick(
    session: Session,
    *,
    run_id: int,
    tick: int,
    selected: str | None,
    energies: dict[str, float],
    position: Sequence[int] | None,
    goal_changes: list[dict[str, Any]],
    record: dict[str, Any] | None = None,
) -> None:
    """Append one tick to the run's history (a Core insert: it runs every tick)."""
    session.execute(
        insert(TickRow).values(
            tick_values(
                run_id=run_id,
                tick=tick,
                selected=selected,
                energies=energies,
                position=position,
                goal_changes=goal_changes,
                record=record,
            )
        )
    )


def tick_values(
    *,
    run_id: int,
    tick: int,
    selected: str | None,
    energies: dict[str, float],
    position: Sequence[int] | None,
    goal_changes: list[dict[str, Any]],
    record: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The column values of one tick row (`add_tick`, `add_ticks`)."""
    return {
        "run_id": run_id,
        "tick": tick,
        "selected": selected,
        "energies": energies,
        "x": None if position is None else int(position[0]),
        "y": None if position is None else int(position[1]),
        "goal_changes": goal_changes,
        "record": record,
        "created": utcnow(),
    }


_TABLES = TickRow.metadata.tables
_INSERT_TICKS = insert(_TABLES[TickRow.__tablename__])
_INSERT_STRUCTURE = insert(_TABLES[StructureRow.__tablename__]).returning(
    _TABLES[StructureRow.__tablename__].c.id
)
_INSERT_TAGS = insert(_TABLES[TagRead.__tablename__])
"""Core statements on the tables (no ORM bookkeeping), for what every tick writes."""


def add_ticks(session: Session, rows: Sequence[dict[str, Any]]) -> None:
    """Append several ticks (`tick_values` each) in one executemany, on the session's
    connection: a Core insert of plain rows, without the ORM's bulk-insert bookkeeping
    (it runs for every tick)."""
    if rows:
        session.connection().execute(_INSERT_TICKS, list(rows))


def get_tick(session: Session, *, run_id: int, tick: int) -> TickRow | None:
    """The stored tick of the run, or None."""
    query = select(TickRow).where(TickRow.run_id == run_id, TickRow.tick == tick)
    return session.scalars(query).first()


def tick_range(session: Session, *, run_id: int) -> tuple[int | None, int | None]:
    """The oldest and newest stored tick of the run (None, None when it has none)."""
    row = session.execute(
        select(func.min(TickRow.tick), func.max(TickRow.tick)).where(TickRow.run_id == run_id)
    ).one()
    return row[0], row[1]


# --- structures ---------------------------------------------------------------------


def add_structure(session: Session, *, run_id: int, tick: int, kind: str, data: Any) -> int:
    """Store a structure (network, goals, map) first in force at `tick`; returns its id."""
    made = session.connection().scalar(
        _INSERT_STRUCTURE, {"run_id": run_id, "tick": tick, "kind": kind, "data": data}
    )
    assert made is not None
    return int(made)


def structures(session: Session, ids: Iterable[int]) -> dict[int, StructureRow]:
    """The structures with these ids, by id."""
    wanted = sorted(set(ids))
    if not wanted:
        return {}
    rows = session.scalars(select(StructureRow).where(StructureRow.id.in_(wanted)))
    return {row.id: row for row in rows}


_TICKS = Run.metadata.tables[TickRow.__tablename__]
_NEWEST_TICK = select(func.max(_TICKS.c.tick)).where(_TICKS.c.run_id == bindparam("run_id"))
_PRUNE_TICKS = delete(_TICKS).where(
    _TICKS.c.run_id == bindparam("run_id"), _TICKS.c.tick <= bindparam("through")
)


def prune_ticks(session: Session, *, run_id: int, keep: int) -> int:
    """Delete all but the newest `keep` ticks of the run (`keep` 0 keeps all)."""
    if keep <= 0:
        return 0
    connection = session.connection()
    newest = connection.scalar(_NEWEST_TICK, {"run_id": run_id})
    if newest is None:
        return 0
    result = connection.execute(_PRUNE_TICKS, {"run_id": run_id, "through": newest - keep})
    return int(getattr(result, "rowcount", 0) or 0)


def ticks_after(session: Session, *, run_id: int, after: int, limit: int) -> list[TickRow]:
    """At most `limit` ticks of the run with a tick number above `after`, in order."""
    query = (
        select(TickRow)
        .where(TickRow.run_id == run_id, TickRow.tick > after)
        .order_by(TickRow.tick)
        .limit(limit)
    )
    return list(session.scalars(query))


def last_ticks(session: Session, *, run_id: int, count: int) -> list[TickRow]:
    """The last `count` ticks of the run, in order (the newest `count`, oldest first)."""
    query = (
        select(TickRow).where(TickRow.run_id == run_id).order_by(TickRow.tick.desc()).limit(count)
    )
    return list(reversed(list(session.scalars(query))))


class TickColumns(NamedTuple):
    """A tick as the Charts page's window reads it (`last_tick_columns`)."""

    tick: int
    selected: str | None
    energies: dict[str, float]
    goal_changes: list[dict[str, Any]]


def json_value(text: Any) -> Any:
    """A JSON column's value from its text: orjson, `json.loads` for what orjson refuses
    (``NaN`` in older stores, nesting beyond 1 024 levels, lone surrogates). Only for
    columns without integers beyond 64 bits (orjson reads those as floats): energies and
    goal changes. A value the driver decoded already (PostgreSQL's JSONB) is kept."""
    if not isinstance(text, str | bytes):
        return text
    try:
        return orjson.loads(text)
    except orjson.JSONDecodeError:
        return json.loads(text)


def last_tick_columns(session: Session, *, run_id: int, count: int) -> list[TickColumns]:
    """`last_ticks` read as (tick, selected, energies, goal_changes) only, without ORM
    objects, the JSON texts decoded by orjson instead of SQLAlchemy's `json.loads` per row
    and the many empty goal-change lists not decoded at all (the window of 3 000 ticks
    read and built in 25-30 ms instead of 48-60 ms): the Charts page waits for this
    (issue 9, item 7)."""
    query = (
        select(
            TickRow.tick,
            TickRow.selected,
            type_coerce(TickRow.energies, Text),
            type_coerce(TickRow.goal_changes, Text),
        )
        .where(TickRow.run_id == run_id)
        .order_by(TickRow.tick.desc())
        .limit(count)
    )
    rows = session.execute(query).all()
    return [
        TickColumns(
            tick, selected, json_value(energies), [] if changes == "[]" else json_value(changes)
        )
        for tick, selected, energies, changes in reversed(rows)
    ]


def iter_ticks(session: Session, *, run_id: int, batch: int = 1_000) -> Iterator[TickRow]:
    """Every tick of the run in order, read `batch` rows at a time."""
    after = -1
    while True:
        rows = ticks_after(session, run_id=run_id, after=after, limit=batch)
        yield from rows
        if len(rows) < batch:
            return
        after = rows[-1].tick


# --- tags -------------------------------------------------------------------------


def add_tags(session: Session, *, run_id: int, tick: int, tags: Iterable[TagRecord]) -> None:
    """Record the tags read at `tick`, accepted or rejected with their reason."""
    rows = [
        {
            "run_id": run_id,
            "tick": tick,
            "object": tag.object,
            "raw": tag.raw,
            "accepted": tag.accepted,
            "reason": tag.reason,
        }
        for tag in tags
    ]
    if rows:
        session.connection().execute(_INSERT_TAGS, rows)


def list_tags(session: Session, *, run_id: int) -> list[TagRead]:
    """The tags the run has read, oldest first."""
    return list(
        session.scalars(select(TagRead).where(TagRead.run_id == run_id).order_by(TagRead.id))
    )


# --- goals ------------------------------------------------------------------------


def sync_goals(session: Session, *, run_id: int, goals: Iterable[GoalRecord]) -> list[GoalRow]:
    """Insert or update the run's goals to match `goals`; returns every goal row by id."""
    existing = {row.name: row for row in list_goals(session, run_id=run_id)}
    for goal in goals:
        row = existing.get(goal.name)
        if row is None:
            row = GoalRow(
                run_id=run_id,
                name=goal.name,
                source_tag=goal.source_tag,
                motivation=goal.motivation,
                status=goal.status,
                reason=goal.reason,
                version=goal.version,
            )
            session.add(row)
            existing[goal.name] = row
        elif (row.motivation, row.status, row.source_tag, row.reason, row.version) != (
            goal.motivation,
            goal.status,
            goal.source_tag,
            goal.reason,
            goal.version,
        ):
            row.motivation = goal.motivation
            row.status = goal.status
            row.source_tag = goal.source_tag
            row.reason = goal.reason
            row.version = goal.version
            row.updated = utcnow()
    session.flush()
    return sorted(existing.values(), key=lambda row: row.id)


def update_goal(session: Session, *, run_id: int, goal: GoalRecord) -> None:
    """Write one goal's motivation, status, source, reason and version (after a command
    changed it)."""
    session.execute(
        update(GoalRow)
        .where(GoalRow.run_id == run_id, GoalRow.name == goal.name)
        .values(
            motivation=goal.motivation,
            status=goal.status,
            source_tag=goal.source_tag,
            reason=goal.reason,
            version=goal.version,
            updated=utcnow(),
        )
        .execution_options(synchronize_session=False)
    )


def list_goals(session: Session, *, run_id: int) -> list[GoalRow]:
    """The run's goals in the order they were learned."""
    return list(
        session.scalars(select(GoalRow).where(GoalRow.run_id == run_id).order_by(GoalRow.id))
    )


def get_goal(session: Session, *, run_id: int, goal_id: int) -> GoalRow | None:
    """The run's goal with this id, or None (also for another run's goal)."""
    row = session.get(GoalRow, goal_id)
    return row if row is not None and row.run_id == run_id else None


# --- behaviours -------------------------------------------------------------------


def sync_behaviours(
    session: Session, *, run_id: int, behaviours: Iterable[BehaviourRecord]
) -> list[BehaviourRow]:
    """Insert the run's newly learned behaviours and refresh changed ones."""
    existing = {row.name: row for row in list_behaviours(session, run_id=run_id)}
    for behaviour in behaviours:
        row = existing.get(behaviour.name)
        if row is None:
            row = BehaviourRow(run_id=run_id, name=behaviour.name)
            session.add(row)
            existing[behaviour.name] = row
        row.preconditions = list(behaviour.preconditions)  # strings and {"any": [...]}
        row.add = list(behaviour.add)
        row.delete = list(behaviour.delete)
        row.action = behaviour.action
        row.source_tag = behaviour.source_tag
    session.flush()
    return sorted(existing.values(), key=lambda row: row.id)


_BEHAVIOURS = Run.metadata.tables[BehaviourRow.__tablename__]


def write_behaviours(
    session: Session, *, run_id: int, behaviours: Sequence[BehaviourRecord]
) -> None:
    """Insert these behaviours of the run, or refresh them where the run has them already
    (Core statements; the run's other behaviours stay as they are). What `sync_behaviours`
    does for the behaviours named, without loading the others."""
    if not behaviours:
        return
    connection = session.connection()
    table = _BEHAVIOURS
    known = set(
        connection.scalars(
            select(table.c.name).where(
                table.c.run_id == run_id, table.c.name.in_([b.name for b in behaviours])
            )
        )
    )

    def values(behaviour: BehaviourRecord) -> dict[str, Any]:
        return {
            "preconditions": list(behaviour.preconditions),
            "add": list(behaviour.add),
            "delete": list(behaviour.delete),
            "action": behaviour.action,
            "source_tag": behaviour.source_tag,
        }

    new = [
        {"run_id": run_id, "name": b.name, "created": utcnow(), **values(b)}
        for b in behaviours
        if b.name not in known
    ]
    if new:
        connection.execute(insert(table), new)
    for behaviour in behaviours:
        if behaviour.name in known:
            connection.execute(
                update(table)
                .where(table.c.run_id == run_id, table.c.name == behaviour.name)
                .values(**values(behaviour))
            )


def list_behaviours(session: Session, *, run_id: int) -> list[BehaviourRow]:
    """The run's behaviours in the order they were learned."""
    query = select(BehaviourRow).where(BehaviourRow.run_id == run_id).order_by(BehaviourRow.id)
    return list(session.scalars(query))
