"""`dbn serve` stops gracefully on SIGTERM and says which access mode is on (issue 8)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.settings import Settings
from app.web.serve import _replace_token, _startup_lines
from tests.web.test_serve import get_json, read_url


def test_serve_when_sigterm_then_stops_gracefully_says_so_and_exits_0(tmp_path: Path) -> None:
    with subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--port", "0", "--db", str(tmp_path / "d.db")],
        cwd=tmp_path,
        env={**os.environ, "DBN_TICK_RATE": "40"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    ) as process:
        try:
            base = read_url(process)
            deadline = time.monotonic() + 30
            while get_json(base + "healthz")["tick"] < 3 and time.monotonic() < deadline:
                time.sleep(0.1)
            process.send_signal(signal.SIGTERM)
            out, err = process.communicate(timeout=20)
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate()
        code = process.returncode
    assert code == 0, err[-2000:]
    assert "dbn: stopped (SIGTERM)" in out
    assert "service stopped" in err  # the lifespan ran its shutdown (runner, store)


def test_startup_line_when_loopback_then_open_mode_and_no_warning() -> None:
    lines = _startup_lines(Settings(host="127.0.0.1"), "http://127.0.0.1:8000/")
    assert lines == [
        "dbn: GUI at http://127.0.0.1:8000/  (API docs at /docs; open access (loopback bind, "
        "no token))"
    ]


def test_startup_line_when_every_interface_then_token_mode_and_warning() -> None:
    lines = _startup_lines(Settings(host="0.0.0.0"), "http://127.0.0.1:8000/")
    assert "token required" in lines[0]
    assert lines[1].startswith("dbn: warning: listening on every interface (0.0.0.0)")
    assert "DBN_ALLOWED_HOSTS" in lines[1]
    assert "token required" in _startup_lines(Settings(host="192.0.2.10"), "x")[0]
    assert len(_startup_lines(Settings(host="192.0.2.10"), "x")) == 1


def test_new_token_when_replaced_then_old_one_refused_and_new_login_url_printed(
    database_url: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from app.store.db import make_engine, make_sessionmaker
    from app.web.security import AccessGate, resolve_token

    settings = Settings(host="0.0.0.0", database_url=database_url)
    engine = make_engine(database_url)
    try:
        first_hash, first = resolve_token(settings, make_sessionmaker(engine))
        _replace_token(settings, "http://127.0.0.1:8000/")
        second_hash, again = resolve_token(settings, make_sessionmaker(engine))
    finally:
        engine.dispose()
    printed = capsys.readouterr().out
    token = printed.rsplit("/login?token=", 1)[1].strip()
    assert first and not again and second_hash != first_hash
    gate = AccessGate(open=False, token_sha256=second_hash)
    assert gate.admits(token) and not gate.admits(first)
    assert "http://127.0.0.1:8000/login?token=" in printed
