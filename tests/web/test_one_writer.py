"""One writer per store: a second `dbn serve` on the same SQLite file refuses to start,
also when both start at once on a fresh file, and a kill -9 leaves no stale lock."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from app.store.lock import StoreBusyError, WriterLock, writer_lock

from .serve_process import DbnServe, get_json

pytestmark = pytest.mark.timeout(120)

REPO = Path(__file__).resolve().parents[2]


def test_two_services_when_started_at_once_on_fresh_file_then_one_runs_other_refuses(
    tmp_path: Path,
) -> None:
    db = tmp_path / "fresh.db"
    services = [DbnServe(db, REPO), DbnServe(db, REPO)]
    try:
        urls = [s.wait_url() for s in services]
        running = [s for s, url in zip(services, urls, strict=True) if url is not None]
        refused = [s for s, url in zip(services, urls, strict=True) if url is None]
        assert (len(running), len(refused)) == (1, 1)
        assert refused[0].exit_code() == 3
        message = refused[0].stderr()
        assert "in use by another dbn service" in message and str(db) in message
        assert f"pid {running[0].process.pid}" in message
        assert "Traceback" not in message and "already exists" not in message
        url = running[0].wait_ready()
        health = get_json(url + "healthz")
        assert health["ok"] is True
    finally:
        for service in services:
            service.close()
    with sqlite3.connect(db) as connection:
        version = connection.execute("select version_num from alembic_version").fetchall()
    assert len(version) == 1


def test_second_service_when_first_killed_9_then_starts_and_continues_the_run(
    tmp_path: Path,
) -> None:
    db = tmp_path / "dbn.db"
    first = DbnServe(db, REPO)
    try:
        url = first.wait_ready()
        run_id = get_json(url + "api/runner")["run_id"]
        first.kill9()  # no chance to release anything: the kernel drops the flock
        second = DbnServe(db, REPO)
        try:
            url = second.wait_ready()
            assert get_json(url + "api/runner")["run_id"] == run_id
        finally:
            second.close()
    finally:
        first.close()


def test_writer_lock_when_held_then_second_refused_until_released(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'dbn.db'}"
    held = writer_lock(url)
    try:
        with pytest.raises(StoreBusyError, match="in use by another dbn service"):
            WriterLock(url).acquire()
    finally:
        held.release()
    with writer_lock(url):  # released: the next holder gets it
        pass


def test_writer_lock_when_in_memory_then_not_needed() -> None:
    lock = writer_lock("sqlite://")
    assert lock.path is None and not lock.held
    writer_lock("sqlite://")  # a second one is fine: nothing is shared
