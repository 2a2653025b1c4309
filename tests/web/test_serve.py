"""`dbn serve` as a person runs it: a real process, its printed URL, stop and start again."""

from __future__ import annotations

import json
import os
import re
import selectors
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any

URL = re.compile(r"GUI at (http://127\.0\.0\.1:\d+/)")


def read_url(process: subprocess.Popen[str], timeout: float = 30) -> str:
    """The GUI URL the process prints, waiting at most `timeout` seconds."""
    assert process.stdout is not None
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if not selector.select(timeout=deadline - time.monotonic()):
                break
            line = process.stdout.readline()
            if not line:
                break
            match = URL.search(line)
            if match:
                return match.group(1)
    raise AssertionError("dbn serve printed no GUI URL")


def get_json(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=5) as response:
        return json.load(response)


def wait_for_tick(base: str, above: int, timeout: float = 30) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        health = get_json(base + "healthz")
        if health["tick"] > above:
            return dict(health)
        time.sleep(0.1)
    raise AssertionError(f"no tick above {above} within {timeout} s")


def serve(db: Path, cwd: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "DBN_TICK_RATE": "40"}
    return subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--port", "0", "--db", str(db)],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )


def stop(process: subprocess.Popen[str]) -> int:
    """Ctrl+C: the service shuts down gracefully, says so and exits with status 0."""
    process.send_signal(signal.SIGINT)
    try:
        code = process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        raise
    assert process.stdout is not None
    assert "dbn: stopped" in process.stdout.read()
    return code


def test_serve_when_started_stopped_and_started_again_then_url_printed_and_run_continues(
    tmp_path: Path,
) -> None:
    db = tmp_path / "robot.db"
    root = Path(__file__).resolve().parents[2]
    with serve(db, root) as process:
        base = read_url(process)
        first = wait_for_tick(base, above=3)
        assert first["ok"] is True
        assert get_json(base + "api/runner")["scenario"] == "dbn-cake"
        assert stop(process) == 0
    stopped_at = first["tick"]
    with serve(db, root) as process:
        base = read_url(process)
        status = get_json(base + "api/runner")
        assert status["tick"] >= stopped_at  # continued, not started afresh
        later = wait_for_tick(base, above=status["tick"])
        assert stop(process) == 0
    assert later["error_count"] == 0
    assert db.exists()


def test_serve_when_scenario_unknown_then_error_and_exit_status_1(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[2]
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "app.cli",
            "serve",
            "--port",
            "0",
            "--scenario",
            "no-such",
            "--db",
            str(tmp_path / "x.db"),
        ],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 1  # a bad input file, not a usage error
    assert "no-such" in result.stderr
