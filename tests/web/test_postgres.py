"""The store and service tests again on a real PostgreSQL, and what only PostgreSQL has.

The imported test functions are the SQLite ones of test_store, test_api, test_restart,
test_runs, test_goal_lifecycle and test_real_agent; here `database_url` is a fresh
database of the session's PostgreSQL server (tests/postgres.py: a copy of a template
migrated once), so they run unchanged against it. They skip with a message where no
PostgreSQL server is installed. The tests below them check the PostgreSQL parts: the
column types (JSONB, a 64-bit seed), the advisory writer lock per robot, several robots
in one store, and a real `dbn serve --db postgresql+psycopg://…`.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import Engine, inspect, text

from app.store import repository
from app.store.db import make_engine, make_sessionmaker
from app.store.lock import StoreBusyError, WriterLock, writer_lock
from app.store.migrate import upgrade
from tests.postgres import PostgresServer
from tests.web.test_api import *  # noqa: F403 (the service's API tests)
from tests.web.test_goal_lifecycle import (  # noqa: F401
    test_goals_carry_version_and_etag_that_change_with_every_change,
    test_if_match_when_stale_then_412_with_current_goal_and_nothing_changed,
)
from tests.web.test_real_agent import (  # noqa: F401
    real_settings,
    test_real_agent_when_restarted_then_run_continues_exactly_as_without_restart,
)
from tests.web.test_restart import *  # noqa: F403
from tests.web.test_runs import *  # noqa: F403
from tests.web.test_store import (  # noqa: F401
    engine,
    test_migrations_when_applied_then_schema_matches_models,
    test_prune_ticks_when_more_than_kept_then_only_newest_remain,
    test_sync_goals_when_goal_changes_then_row_updated_not_duplicated,
)

from .serve_process import DbnServe, get_json

# a stress test of the loop at 500 ticks/s with a 10 s deadline: on PostgreSQL every
# commit is a round trip, so on a loaded machine it measures the machine, not a race
del test_api_when_reads_race_a_fast_loop_then_no_errors  # noqa: F821

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def database_url(postgres_server: PostgresServer) -> str:
    """A fresh, migrated PostgreSQL database for this test."""
    return postgres_server.database()


@pytest.fixture
def pg_engine(database_url: str) -> Iterator[Engine]:
    store = make_engine(database_url)
    yield store
    store.dispose()


def test_postgresql_when_migrated_then_jsonb_rows_json_snapshot_and_64_bit_seed(
    pg_engine: Engine,
) -> None:
    columns = {
        (table, column["name"]): str(column["type"])
        for table in ("runs", "ticks", "behaviours", "tags")
        for column in inspect(pg_engine).get_columns(table)
    }
    assert columns["ticks", "energies"] == "JSONB"
    assert columns["ticks", "goal_changes"] == "JSONB"
    assert columns["behaviours", "preconditions"] == "JSONB"
    assert columns["tags", "raw"] == "JSONB"
    assert columns["runs", "snapshot"] == "JSON"  # key order kept: the agent's own order
    assert columns["runs", "seed"] == "BIGINT"
    assert columns["runs", "robot"] == "VARCHAR(64)"


def test_postgresql_when_seed_is_64_bit_and_snapshot_ordered_then_both_read_back(
    pg_engine: Engine,
) -> None:
    sessions = make_sessionmaker(pg_engine)
    snapshot = {"zeta": 1, "alpha": {"b": 2, "a": 1}}
    with sessions.begin() as session:
        run_id = repository.create_run(
            session, scenario="s", seed=2**63 - 1, require_approval=None, snapshot=snapshot
        ).id
    with sessions() as session:
        run = repository.get_run(session, run_id=run_id)
        assert run is not None and run.seed == 2**63 - 1
        assert list(run.snapshot or {}) == ["zeta", "alpha"]
        assert list((run.snapshot or {})["alpha"]) == ["b", "a"]


def test_migrations_when_downgraded_to_base_and_up_again_on_postgresql_then_at_head(
    postgres_server: PostgresServer,
) -> None:
    from alembic import command

    from app.store.migrate import alembic_config

    store = make_engine(postgres_server.database(migrated=False))
    try:
        upgrade(store)
        config = alembic_config()
        with store.begin() as connection:
            config.attributes["connection"] = connection
            command.downgrade(config, "base")
        assert set(inspect(store).get_table_names()) == {"alembic_version"}
        upgrade(store)
        with store.connect() as connection:
            version = connection.execute(text("SELECT version_num FROM alembic_version"))
            assert version.scalar() == "0006_robots"
    finally:
        store.dispose()


def test_writer_lock_on_postgresql_when_same_robot_then_refused_naming_holder_other_robot_ok(
    database_url: str,
) -> None:
    held = writer_lock(database_url, "kitchen")
    try:
        assert held.held
        with pytest.raises(StoreBusyError) as refused:
            WriterLock(database_url, "kitchen").acquire()
        message = str(refused.value)
        assert "robot 'kitchen'" in message and "in use by another dbn service" in message
        assert f"pid {__import__('os').getpid()}, started" in message
        assert "password" not in message
        with writer_lock(database_url, "garden") as other:  # another robot: its own lock
            assert other.held
    finally:
        held.release()
    with writer_lock(database_url, "kitchen"):  # released: the next holder gets it
        pass


def test_robots_when_two_share_a_postgresql_store_then_each_continues_its_own_run(
    database_url: str,
) -> None:
    store = make_engine(database_url)
    sessions = make_sessionmaker(store)
    try:
        with sessions.begin() as session:
            for robot, seed in (("a", 1), ("b", 2), ("a", 3)):
                repository.create_run(
                    session,
                    scenario="s",
                    seed=seed,
                    require_approval=None,
                    snapshot={},
                    robot=robot,
                )
        with sessions() as session:
            latest = {r: repository.latest_run(session, robot=r) for r in ("a", "b", "c")}
            assert {r: run and run.seed for r, run in latest.items()} == {
                "a": 3,
                "b": 2,
                "c": None,
            }
            assert repository.list_robots(session) == [("a", 2), ("b", 1)]
            assert [run.seed for run in repository.list_runs(session, robot="a")] == [3, 1]
    finally:
        store.dispose()


@pytest.mark.anyio
async def test_services_when_two_robots_on_one_postgresql_store_then_separate_runs(
    start_service: Any, make_settings: Any
) -> None:
    async with (
        start_service(make_settings(robot="kitchen", seed=1)) as kitchen,
        start_service(make_settings(robot="garden", seed=2)) as garden,
    ):
        for service, times in ((kitchen, 3), (garden, 1)):
            for _ in range(times):
                await service.client.post(service.url("step"), json={})
        k = (await kitchen.client.get(kitchen.url("get_runner"))).json()
        g = (await garden.client.get(garden.url("get_runner"))).json()
        assert (k["robot"], k["tick"], g["robot"], g["tick"]) == ("kitchen", 3, "garden", 1)
        assert k["run_id"] != g["run_id"]
    async with start_service(make_settings(robot="kitchen", seed=1)) as kitchen:
        again = (await kitchen.client.get(kitchen.url("get_runner"))).json()
        assert (again["run_id"], again["tick"]) == (k["run_id"], 3)


@pytest.mark.timeout(120)
def test_dbn_serve_on_postgresql_when_second_service_of_same_robot_then_exit_3(
    tmp_path: Path, database_url: str
) -> None:
    log = tmp_path / "serve"
    first = DbnServe(log, REPO, "--db", database_url, "--robot", "r1")
    try:
        url = first.wait_ready()
        assert get_json(url + "api/runner")["robot"] == "r1"
        second = DbnServe(log, REPO, "--db", database_url, "--robot", "r1")
        try:
            assert second.wait_url() is None and second.exit_code() == 3
            message = second.stderr()
            assert "robot 'r1'" in message and f"pid {first.process.pid}" in message
            assert "Traceback" not in message
        finally:
            second.close()
    finally:
        first.close()
