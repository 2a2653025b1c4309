"""The store: migrations as the schema's only source, SQLite pragmas, repository functions."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import Engine, inspect, text

from app.engine.vocabulary import GoalStatus
from app.store import repository
from app.store.db import BUSY_TIMEOUT_MS, make_engine, make_sessionmaker
from app.store.migrate import alembic_config, upgrade
from app.store.models import Base


@pytest.fixture
def engine(database_url: str) -> Iterator[Engine]:
    engine = make_engine(database_url)
    yield engine
    engine.dispose()


def test_migrations_when_applied_then_schema_matches_models(engine: Engine) -> None:
    with engine.connect() as connection:
        context = MigrationContext.configure(
            connection, opts={"compare_type": True, "render_as_batch": True}
        )
        assert compare_metadata(context, Base.metadata) == []


def test_migrations_when_applied_to_empty_file_then_every_table_exists(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'fresh.db'}")
    try:
        upgrade(engine)
        tables = set(inspect(engine).get_table_names())
    finally:
        engine.dispose()
    assert tables == {
        "alembic_version",
        "runs",
        "tags",
        "goals",
        "behaviours",
        "ticks",
        "access_tokens",
        "commands",
        "structures",
        "snapshots",
        "command_log",
    }


def test_migrations_when_downgraded_to_base_then_tables_gone(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'down.db'}")
    try:
        upgrade(engine)
        config = alembic_config()
        with engine.begin() as connection:
            config.attributes["connection"] = connection
            command.downgrade(config, "base")
        tables = set(inspect(engine).get_table_names())
    finally:
        engine.dispose()
    assert tables == {"alembic_version"}


def test_engine_when_sqlite_file_then_wal_busy_timeout_and_foreign_keys(engine: Engine) -> None:
    with engine.connect() as connection:
        assert connection.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert connection.execute(text("PRAGMA busy_timeout")).scalar() == BUSY_TIMEOUT_MS
        assert connection.execute(text("PRAGMA foreign_keys")).scalar() == 1


def test_engine_when_in_memory_then_every_session_sees_one_database() -> None:
    engine = make_engine("sqlite://")
    try:
        upgrade(engine)
        sessions = make_sessionmaker(engine)
        with sessions.begin() as session:
            repository.create_run(
                session, scenario="s", seed=1, require_approval=None, snapshot=None
            )
        with sessions() as session:
            run = repository.latest_run(session)
            assert run is not None and run.seed == 1
    finally:
        engine.dispose()


def test_goal_status_when_not_a_status_then_database_rejects_it(engine: Engine) -> None:
    sessions = make_sessionmaker(engine)
    with sessions.begin() as session:
        run = repository.create_run(
            session, scenario="s", seed=0, require_approval=None, snapshot=None
        )
        run_id = run.id
    with pytest.raises(Exception, match="CHECK constraint failed"), engine.begin() as connection:
        connection.execute(
            text(
                "INSERT INTO goals (run_id, name, motivation, status, created, updated) "
                "VALUES (:run, 'G', 1, 'sleeping', '2020-01-01', '2020-01-01')"
            ),
            {"run": run_id},
        )


def test_sync_goals_when_goal_changes_then_row_updated_not_duplicated(engine: Engine) -> None:
    sessions = make_sessionmaker(engine)
    with sessions.begin() as session:
        run_id = repository.create_run(
            session, scenario="s", seed=0, require_approval=None, snapshot=None
        ).id
        first = repository.sync_goals(
            session,
            run_id=run_id,
            goals=[repository.GoalRecord("Bake Cake", 1.0, GoalStatus.NEW, "Kitchen")],
        )
        second = repository.sync_goals(
            session,
            run_id=run_id,
            goals=[repository.GoalRecord("Bake Cake", 0.4, GoalStatus.ACTIVE, "Kitchen")],
        )
    assert [row.id for row in second] == [first[0].id]
    assert (second[0].motivation, second[0].status) == (0.4, GoalStatus.ACTIVE)
    assert second[0].created.tzinfo is not None


def test_prune_ticks_when_more_than_kept_then_only_newest_remain(engine: Engine) -> None:
    sessions = make_sessionmaker(engine)
    with sessions.begin() as session:
        run_id = repository.create_run(
            session, scenario="s", seed=0, require_approval=None, snapshot=None
        ).id
        for tick in range(1, 11):
            repository.add_tick(
                session,
                run_id=run_id,
                tick=tick,
                selected=None,
                energies={},
                position=None,
                goal_changes=[],
            )
        session.flush()
        assert repository.prune_ticks(session, run_id=run_id, keep=3) == 7
        ticks = [row.tick for row in repository.iter_ticks(session, run_id=run_id, batch=2)]
    assert ticks == [8, 9, 10]
