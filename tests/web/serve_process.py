"""`dbn serve` as a real process for the one-writer and kill -9 tests: started on
127.0.0.1 with a free port, its printed URL read with a deadline, always killed."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

URL = re.compile(r"GUI at (http://127\.0\.0\.1:\d+/)")


class DbnServe:
    """One ``dbn serve`` subprocess; `url` once it printed it, `kill9` ends it.

    Its output goes to files next to the database (a pipe nobody reads would fill up
    and stall the server)."""

    count = 0

    def __init__(self, db: Path, cwd: Path, *args: str, **env: str) -> None:
        """`args` come after ``--db db`` (a later ``--db URL`` there wins; `db` then only
        names the output files)."""
        DbnServe.count += 1
        self.out_path = db.with_name(f"{db.name}.{DbnServe.count}.out")
        self.err_path = db.with_name(f"{db.name}.{DbnServe.count}.err")
        with self.out_path.open("w") as out, self.err_path.open("w") as err:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "app.cli", "serve", "--port", "0", "--db", str(db), *args],
                cwd=cwd,
                env={**os.environ, "DBN_TICK_RATE": "40", **env},
                stdout=out,
                stderr=err,
                text=True,
            )
        self.url: str | None = None

    def wait_url(self, timeout: float = 30) -> str | None:
        """The GUI URL it prints, or None if it exits (or stays silent) first."""
        deadline = time.monotonic() + timeout
        while self.url is None and time.monotonic() < deadline:
            match = URL.search(self.out_path.read_text())
            if match:
                self.url = match.group(1)
            elif self.process.poll() is not None:
                return None
            else:
                time.sleep(0.02)
        return self.url

    def wait_ready(self, timeout: float = 30) -> str:
        """The URL, once /healthz answers (the lifespan has started)."""
        url = self.wait_url(timeout)
        assert url is not None, f"dbn serve did not start: {self.stderr()}"
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                get_json(url + "healthz")
                return url
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                time.sleep(0.05)
        raise AssertionError("dbn serve never answered /healthz")

    def exit_code(self, timeout: float = 30) -> int:
        return self.process.wait(timeout=timeout)

    def stderr(self) -> str:
        """What it wrote on stderr so far."""
        return self.err_path.read_text()

    def kill9(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=10)

    def close(self) -> None:
        """Kill it if it still runs."""
        self.kill9()


def get_json(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.load(response)


def send_json(method: str, url: str, body: Any) -> tuple[int, Any]:
    request = urllib.request.Request(
        url,
        data=json.dumps(body).encode(),
        method=method,
        headers={"Content-Type": "application/json"},
    )
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status, json.load(response)
    except urllib.error.HTTPError as error:
        return error.code, json.loads(error.read() or b"null")
