"""One writer per robot and store: a file lock beside SQLite, an advisory lock on PostgreSQL.

`writer_lock(url, robot)` takes, for an SQLite file, ``<database>.lock`` (the default
robot) or ``<database>.<robot>.lock`` with ``flock(LOCK_EX | LOCK_NB)`` and keeps it
while the service runs: a second service of the same robot on the same file gets
`StoreBusyError` (naming the holder's pid and start time, which the holder writes into
the file) and refuses to start. The kernel releases a ``flock`` when its process ends in
any way, kill -9 included, so a stale lock never blocks the next start.

On PostgreSQL the lock is the session-level advisory lock ``pg_try_advisory_lock(k1,
k2)``, k1 = `ADVISORY_NAMESPACE` and k2 the CRC-32 of the robot's name (as a signed
32-bit key), held on a connection of its own for as long as the service runs; the
connection's ``application_name`` carries the holder's pid and start time, which a
refused service reads from ``pg_stat_activity``. The server drops the lock when that
connection ends, also when its process is killed. Several robots write to one database
at once, one service each.

`migration_lock` serialises migrations from any caller: blocking, on
``<database>.migrate.lock`` for SQLite files, and ``pg_advisory_xact_lock`` inside the
migration's own transaction on PostgreSQL (`lock_migrations`), so two processes on a
fresh store never both create the tables. In-memory SQLite needs no lock (one process by
definition).
"""

from __future__ import annotations

import fcntl
import os
import time
import zlib
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from datetime import UTC, datetime
from pathlib import Path
from typing import Final

from sqlalchemy import Connection, Engine, create_engine, text
from sqlalchemy.engine import make_url
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.pool import NullPool

from app.store.models import DEFAULT_ROBOT

ADVISORY_NAMESPACE: Final = 0x6462_6E00
"""First key of dbn's PostgreSQL advisory locks ("dbn\\0"), so they never meet another
application's locks in the same database."""
MIGRATION_KEY: Final = 0
"""Second key of the migration lock (`robot_key` is never 0)."""


class StoreBusyError(RuntimeError):
    """Another process holds the store's writer lock."""


def is_postgresql(url: str) -> bool:
    return make_url(url).get_backend_name() == "postgresql"


def robot_key(robot: str) -> int:
    """The robot's advisory-lock key: CRC-32 of its UTF-8 name as a signed 32-bit int."""
    key = zlib.crc32(robot.encode())
    key = key - 2**32 if key >= 2**31 else key
    return key or 1


def lock_path(url: str, suffix: str = ".lock") -> Path | None:
    """The lock file of an SQLite file URL, or None (in-memory or not SQLite)."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or parsed.database in (None, "", ":memory:"):
        return None
    return Path(parsed.database).resolve().with_name(Path(parsed.database).name + suffix)


def _holder_text() -> str:
    started = datetime.now(UTC).isoformat(timespec="seconds")
    return f"pid {os.getpid()}, started {started}"


class WriterLock:
    """The held writer lock of one robot in one store (a no-op for stores that need none)."""

    def __init__(self, url: str, robot: str = DEFAULT_ROBOT) -> None:
        self.url = url
        self.robot = robot
        suffix = ".lock" if robot == DEFAULT_ROBOT else f".{robot}.lock"
        self.path = lock_path(url, suffix)
        self._fd: int | None = None
        self._engine: Engine | None = None
        self._connection: Connection | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None or self._connection is not None

    def _refusal(self, holder: str, store: str) -> StoreBusyError:
        robot = "" if self.robot == DEFAULT_ROBOT else f"robot {self.robot!r} of "
        return StoreBusyError(
            f"{robot}the store {store} is in use by another dbn service ({holder}); "
            "stop it first, or give this one another database (--db)"
            + (" or another robot (--robot)" if is_postgresql(self.url) or robot else "")
        )

    def _acquire_postgresql(self) -> WriterLock:
        holder = _holder_text()
        engine = create_engine(
            self.url,
            poolclass=NullPool,
            connect_args={"application_name": f"dbn {holder}"[:63]},
        )
        connection = engine.connect()
        key = robot_key(self.robot)
        try:
            got = connection.execute(
                text("SELECT pg_try_advisory_lock(:k1, :k2)"),
                {"k1": ADVISORY_NAMESPACE, "k2": key},
            ).scalar()
            connection.commit()
            if not got:
                name = connection.execute(
                    text(
                        "SELECT a.application_name FROM pg_locks l JOIN pg_stat_activity a "
                        "ON a.pid = l.pid WHERE l.locktype = 'advisory' AND l.granted "
                        "AND l.classid = CAST(:k1 AS oid) AND l.objid = CAST(:k2 AS oid) "
                        "AND l.objsubid = 2"
                    ),
                    {"k1": ADVISORY_NAMESPACE, "k2": key % 2**32},
                ).scalar()
                holder_text = str(name or "unknown").removeprefix("dbn ")
                raise self._refusal(holder_text, engine.url.render_as_string())
        except BaseException:
            connection.close()
            engine.dispose()
            raise
        self._engine, self._connection = engine, connection
        return self

    def acquire(self) -> WriterLock:
        """Take the lock or raise `StoreBusyError` at once (never waits)."""
        if self.held:
            return self
        if is_postgresql(self.url):
            return self._acquire_postgresql()
        if self.path is None:
            return self
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise self._refusal(holder, str(make_url(self.url).database)) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{_holder_text()}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        """Give the lock up (idempotent); the file stays, empty, for the next holder."""
        if self._connection is not None:
            connection, self._connection = self._connection, None
            # unlock explicitly: closing the connection releases the lock too, but only once
            # the server has noticed, after this returned (a next holder in this very
            # process would then be refused); a lost connection has lost the lock already
            try:
                with suppress(SQLAlchemyError):
                    connection.execute(
                        text("SELECT pg_advisory_unlock(:k1, :k2)"),
                        {"k1": ADVISORY_NAMESPACE, "k2": robot_key(self.robot)},
                    )
                    connection.commit()
            finally:
                connection.close()
                if self._engine is not None:
                    self._engine.dispose()
                self._engine = None
            return
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            os.ftruncate(fd, 0)
        finally:
            os.close(fd)  # closing the descriptor releases the flock

    def __enter__(self) -> WriterLock:
        return self.acquire()

    def __exit__(self, *_exc: object) -> None:
        self.release()


def writer_lock(url: str, robot: str = DEFAULT_ROBOT) -> WriterLock:
    """The writer lock of `robot` in the store, taken (see the module docstring)."""
    return WriterLock(url, robot).acquire()


def lock_migrations(connection: Connection) -> None:
    """On PostgreSQL, wait for the migration lock inside `connection`'s transaction (it
    is released at commit or rollback); other backends: nothing to do here."""
    if connection.dialect.name == "postgresql":
        connection.execute(
            text("SELECT pg_advisory_xact_lock(:k1, :k2)"),
            {"k1": ADVISORY_NAMESPACE, "k2": MIGRATION_KEY},
        )


@contextmanager
def migration_lock(url: str, timeout: float = 60.0) -> Iterator[None]:
    """Hold ``<database>.migrate.lock`` while migrating; waits up to `timeout` seconds."""
    path = lock_path(url, ".migrate.lock")
    if path is None:
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise StoreBusyError(
                        f"migrations of {str(path)[: -len('.migrate.lock')]} did not finish "
                        f"within {timeout:g} s in another process"
                    ) from None
                time.sleep(0.05)
        yield
    finally:
        os.close(fd)
