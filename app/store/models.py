"""Typed SQLAlchemy 2 models of the on-board store (§3.4).

A *run* is one scenario played with one seed; it keeps a recent snapshot of the agent
(`Run.tick` is the tick it was taken at) and the journal of goal commands since
(`CommandRow`), so a restarted service continues it exactly by replaying the ticks and
commands after the snapshot. Goals, behaviours and tags read belong to a
run and mirror what the robot learned; the tick history keeps, per tick, the selected
behaviour, the energies and the robot's position.

The schema comes from the Alembic migrations only (``migrations/versions``); these
classes describe it for queries and for ``alembic revision --autogenerate``.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    DateTime,
    Dialect,
    Enum,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Text,
    TypeDecorator,
    UniqueConstraint,
)
from sqlalchemy.dialects.postgresql import JSONB
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from app.engine.vocabulary import GoalStatus

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


JSONDocument = JSON().with_variant(JSONB(), "postgresql")
"""A JSON column: JSONB on PostgreSQL (binary, indexable), SQLite's JSON text elsewhere.
JSONB keeps lists in order but not the order of an object's keys."""

OrderedJSON = JSON
"""A JSON document kept as written, key order included (``json`` on PostgreSQL): the agent
snapshot, whose dicts' order is the agent's own order (behaviours declared first win
ties; energies are summed in that order), so a restored agent is the same agent."""

BigInt = BigInteger().with_variant(Integer(), "sqlite")
"""A signed 64-bit integer: BIGINT on PostgreSQL (INTEGER there is 32-bit); SQLite's
INTEGER is 64-bit already (and keeps its type name, so existing files need no change)."""

DEFAULT_ROBOT = "default"
"""The robot of a store that names none (every run before robots existed)."""


def utcnow() -> datetime:
    """The current time, timezone-aware in UTC."""
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """A timestamp stored as naive UTC (SQLite keeps no zone) and read back aware."""

    impl = DateTime
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("naive datetime given to a UTC column")
        return value.astimezone(UTC).replace(tzinfo=None)

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        return None if value is None else value.replace(tzinfo=UTC)


class Base(DeclarativeBase):
    """Declarative base with a constraint naming convention (stable migration names)."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)


class Run(Base):
    """One scenario played with one seed by one robot; `snapshot` lets a restart
    continue it. Several robots share a store: each service continues its robot's
    newest run."""

    __tablename__ = "runs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    robot: Mapped[str] = mapped_column(
        String(64), default=DEFAULT_ROBOT, server_default=DEFAULT_ROBOT, index=True
    )
    scenario: Mapped[str] = mapped_column(String(500))
    seed: Mapped[int] = mapped_column(BigInt)
    require_approval: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    updated: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow, onupdate=utcnow)
    tick: Mapped[int] = mapped_column(Integer, default=0)
    snapshot: Mapped[dict[str, Any] | None] = mapped_column(OrderedJSON, nullable=True)
    origin_run_id: Mapped[int | None] = mapped_column(Integer, nullable=True)
    """The run this one was forked from (`POST /api/runs/fork`), else null."""
    origin_tick: Mapped[int | None] = mapped_column(Integer, nullable=True)
    """The tick of the origin run the fork re-decides first (its state before it)."""
    overrides: Mapped[dict[str, Any] | None] = mapped_column(JSONDocument, nullable=True)
    """What a fork changed: ``{"params", "options", "motivations"}`` laid over the scenario
    (params and options are applied again when the run is restored)."""


class TagRead(Base):
    """A wireless tag the robot read, accepted or rejected with a human-readable reason."""

    __tablename__ = "tags"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    tick: Mapped[int] = mapped_column(Integer)
    object: Mapped[str] = mapped_column(String(500))
    raw: Mapped[Any] = mapped_column(JSONDocument, nullable=True)
    accepted: Mapped[bool] = mapped_column(Boolean)
    reason: Mapped[str | None] = mapped_column(Text, nullable=True)
    read_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class GoalRow(Base):
    """A goal the robot has (from its start or from a tag) with its motivation and status."""

    __tablename__ = "goals"
    __table_args__ = (UniqueConstraint("run_id", "name"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(500))
    source_tag: Mapped[str | None] = mapped_column(String(500), nullable=True)
    motivation: Mapped[float] = mapped_column(Float)
    status: Mapped[GoalStatus] = mapped_column(
        Enum(
            GoalStatus,
            name="goal_status",
            native_enum=False,
            create_constraint=True,
            length=16,
            values_callable=lambda enum: [member.value for member in enum],
            validate_strings=True,
        )
    )
    reason: Mapped[str | None] = mapped_column(Text, nullable=True)
    """Why it failed (null unless `failed`)."""
    version: Mapped[int] = mapped_column(Integer, default=1, server_default="1")
    """+1 on every change of the goal (the API's ETag / If-Match)."""
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    updated: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow, onupdate=utcnow)


class BehaviourRow(Base):
    """A behaviour the robot knows, with its lists and simulator action (as data)."""

    __tablename__ = "behaviours"
    __table_args__ = (UniqueConstraint("run_id", "name"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(500))
    preconditions: Mapped[list[Any]] = mapped_column(
        JSONDocument, default=list
    )  # str or {"any": [...]}
    add: Mapped[list[str]] = mapped_column(JSONDocument, default=list)
    delete: Mapped[list[str]] = mapped_column(JSONDocument, default=list)
    action: Mapped[dict[str, Any] | None] = mapped_column(JSONDocument, nullable=True)
    source_tag: Mapped[str | None] = mapped_column(String(500), nullable=True)
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class TickRow(Base):
    """One tick of a run: selected behaviour, energies, robot position, goal changes."""

    __tablename__ = "ticks"
    __table_args__ = (UniqueConstraint("run_id", "tick"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    tick: Mapped[int] = mapped_column(Integer)
    selected: Mapped[str | None] = mapped_column(String(500), nullable=True)
    energies: Mapped[dict[str, float]] = mapped_column(JSONDocument, default=dict)
    x: Mapped[int | None] = mapped_column(Integer, nullable=True)
    y: Mapped[int | None] = mapped_column(Integer, nullable=True)
    goal_changes: Mapped[list[dict[str, Any]]] = mapped_column(JSONDocument, default=list)
    record: Mapped[dict[str, Any] | None] = mapped_column(JSONDocument, nullable=True)
    """The tick's decision record in compact form (`app.web.decisions`): the numbers of
    the decision and the world, and the ids of the `StructureRow`s it refers to."""
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class StructureRow(Base):
    """A part of a tick record that rarely changes, written only when it does.

    `kind` is ``network`` (nodes and links of the decision's network, without energies),
    ``goals`` (the goals' views) or ``map`` (the memory map and the known objects); every
    tick record names the rows in force at that tick.
    """

    __tablename__ = "structures"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    tick: Mapped[int] = mapped_column(Integer)
    """The first tick it was in force."""
    kind: Mapped[str] = mapped_column(String(16))
    data: Mapped[Any] = mapped_column(JSONDocument)


class SnapshotRow(Base):
    """A past snapshot of the agent, kept for what-if and fork at a past tick.

    `commands_through` is the id of the last `CommandLogRow` the snapshot includes, so the
    commands after it replay onto it exactly, even for a snapshot taken between commands.
    """

    __tablename__ = "snapshots"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    tick: Mapped[int] = mapped_column(Integer)
    commands_through: Mapped[int] = mapped_column(Integer, default=0)
    snapshot: Mapped[dict[str, Any]] = mapped_column(OrderedJSON)
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class CommandLogRow(Base):
    """Every goal command of a run, kept (the `CommandRow` journal is emptied by each
    snapshot): with `SnapshotRow` it rebuilds the agent at any past tick."""

    __tablename__ = "command_log"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    tick: Mapped[int] = mapped_column(Integer)
    command: Mapped[str] = mapped_column(String(16))
    goal: Mapped[str] = mapped_column(String(500))
    motivation: Mapped[float | None] = mapped_column(Float, nullable=True)
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class AccessToken(Base):
    """The service's generated access token, kept as its SHA-256 only (issue 8).

    Used on a non-loopback bind when no ``DBN_TOKEN`` is set; the token itself is printed
    once, when it is made, and never stored.
    """

    __tablename__ = "access_tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    token_sha256: Mapped[str] = mapped_column(String(64))
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class CommandRow(Base):
    """A goal command a person gave, journalled until the run's next snapshot.

    `tick` is the agent's tick when it was applied (after that tick, before the next);
    replaying the journal in id order over the snapshot gives the run's state back.
    """

    __tablename__ = "commands"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), index=True)
    tick: Mapped[int] = mapped_column(Integer)
    command: Mapped[str] = mapped_column(String(16))
    goal: Mapped[str] = mapped_column(String(500))
    motivation: Mapped[float | None] = mapped_column(Float, nullable=True)
    created: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
