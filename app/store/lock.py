"""One writer per store: an exclusive lock on a file next to the SQLite database.

`writer_lock(url)` takes ``<database>.lock`` with ``flock(LOCK_EX | LOCK_NB)`` and keeps
it while the service runs: a second service on the same file gets `StoreBusyError`
(naming the holder's pid and start time, which the holder writes into the file) and
refuses to start. The kernel releases a ``flock`` when its process ends in any way,
kill -9 included, so a stale lock never blocks the next start. `migration_lock` is the
same kind of lock, blocking, on ``<database>.migrate.lock``: migrations from any caller
run one at a time, so two processes on a fresh file never both create the tables.

In-memory SQLite needs no lock (one process by definition); other backends are not
locked here (PostgreSQL's advisory lock comes with the PostgreSQL work).
"""

from __future__ import annotations

import fcntl
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy.engine import make_url


class StoreBusyError(RuntimeError):
    """Another process holds the store's writer lock."""


def lock_path(url: str, suffix: str = ".lock") -> Path | None:
    """The lock file of an SQLite file URL, or None (in-memory or not SQLite)."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or parsed.database in (None, "", ":memory:"):
        return None
    return Path(parsed.database).resolve().with_name(Path(parsed.database).name + suffix)


class WriterLock:
    """The held writer lock of one store (a no-op for stores that need none)."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.path = lock_path(url)
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> WriterLock:
        """Take the lock or raise `StoreBusyError` at once (never waits)."""
        if self.path is None or self._fd is not None:
            return self
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            database = self.path.with_suffix("")
            raise StoreBusyError(
                f"the store {database} is in use by another dbn service ({holder}); "
                "stop it first, or give this one another database (--db)"
            ) from None
        os.ftruncate(fd, 0)
        started = datetime.now(UTC).isoformat(timespec="seconds")
        os.pwrite(fd, f"pid {os.getpid()}, started {started}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        """Give the lock up (idempotent); the file stays, empty, for the next holder."""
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


def writer_lock(url: str) -> WriterLock:
    """The store's writer lock, taken (see the module docstring)."""
    return WriterLock(url).acquire()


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
