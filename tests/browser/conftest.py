"""Fixtures of the browser tests: a live service on 127.0.0.1 and headless Chromium.

`live_server` starts `dbn serve` in a subprocess (``--port 0``, so the port is free by
construction and printed back), on a temporary SQLite file, with a fast tick rate and
the scenario a test names; it is stopped when the test ends (and, should pytest die,
by the kernel: the child asks for SIGTERM when its parent goes). Playwright drives
Debian's Chromium through ``executable_path`` (Playwright cannot download browsers
here); without /usr/bin/chromium the tests are skipped, saying so.

Pages opened through `open_page` each get their own browser context (their own SSE
client, like separate browsers); an uncaught JavaScript error or an alert dialog on any
of them fails the test. Screenshots go to ``artifacts/screenshots/`` (named in the
README; CI keeps the folder).
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest

CHROMIUM = Path(os.environ.get("DBN_CHROMIUM", "/usr/bin/chromium"))
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
PROJECT_DIR = Path(__file__).resolve().parents[2]
SCREENSHOTS = PROJECT_DIR / "artifacts" / "screenshots"
START_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 10.0
UI_TIMEOUT_MS = 20_000


# The child asks Linux for SIGTERM when its parent (pytest) dies, then runs `dbn`.
_CHILD = (
    "import ctypes, runpy, signal, sys\n"
    "try:\n"
    "    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG\n"
    "except (OSError, AttributeError):\n"
    "    pass\n"
    "sys.argv[0] = 'dbn'\n"
    "runpy.run_module('app.cli', run_name='__main__', alter_sys=True)\n"
)


class LiveServer:
    """`dbn serve` in a subprocess: its URL, database file, log and a small HTTP client.

    `restart()` stops it (as Ctrl-C would) and starts it again on the same port and
    database, as a person restarting the service would.
    """

    def __init__(self, folder: Path, scenario: str, tick_rate: float, env: dict[str, str]):
        self.folder = folder
        self.scenario = scenario
        self.database = folder / "dbn.db"
        self.log = folder / "server.log"
        self.env = {
            **os.environ,
            "DBN_TICK_RATE": str(tick_rate),
            "PYTHONUNBUFFERED": "1",
            **env,
        }
        self.url = ""
        self.port = 0
        self.process: subprocess.Popen[str] | None = None
        self.pumping: threading.Thread | None = None
        self.client = httpx.Client(timeout=10.0)

    def api(self, method: str, path: str, body: Any = None) -> Any:
        """Call the JSON API; raise on an HTTP error status. A command without a body sends
        ``{}``, as the GUI does (the service takes only JSON for changes)."""
        if body is None and method.upper() != "GET":
            body = {}
        response = self.client.request(method, self.url + path, json=body)
        response.raise_for_status()
        return response.json() if response.content else None

    def goal(self, name: str) -> dict[str, Any] | None:
        """The goal called `name` as GET /api/goals shows it, or None."""
        goals: list[dict[str, Any]] = self.api("GET", "/api/goals")
        return next((g for g in goals if g["name"] == name), None)

    def wait_for(
        self, condition: Callable[[], Any], what: str, timeout: float = START_TIMEOUT_S
    ) -> Any:
        """Poll `condition` until it returns something truthy, or fail saying `what`."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = condition()
            if value:
                return value
            time.sleep(0.1)
        pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}\n{self.log_tail()}")

    def log_tail(self, lines: int = 40) -> str:
        text = self.log.read_text(encoding="utf-8", errors="replace") if self.log.exists() else ""
        return "server log (tail):\n" + "\n".join(text.splitlines()[-lines:])

    def start(self) -> None:
        """Start the service (on a free port the first time, on the same one after)."""
        command = [
            sys.executable,
            "-c",
            _CHILD,
            "serve",
            "--host",
            "127.0.0.1",
            "--port",
            str(self.port),
            "--db",
            str(self.database),
            "--scenario",
            self.scenario,
            "--seed",
            "0",
        ]
        with self.log.open("a", encoding="utf-8") as log_file:
            process = subprocess.Popen(
                command,
                cwd=self.folder,
                env=self.env,
                stdout=subprocess.PIPE,
                stderr=log_file,
                text=True,
            )
        self.process = process
        lines: queue.Queue[str | None] = queue.Queue()

        def pump() -> None:
            assert process.stdout is not None
            with self.log.open("a", encoding="utf-8") as out:
                for line in process.stdout:
                    lines.put(line)
                    out.write(line)
                    out.flush()
            lines.put(None)

        self.pumping = threading.Thread(target=pump, name="dbn-serve-stdout", daemon=True)
        self.pumping.start()
        url = None
        deadline = time.monotonic() + START_TIMEOUT_S
        while url is None and time.monotonic() < deadline:
            try:
                line = lines.get(timeout=0.2)
            except queue.Empty:
                continue
            if line is None:
                break
            if line.startswith("dbn: GUI at "):
                url = line.split()[3].rstrip("/")
        if url is None:
            self.stop()
            pytest.fail(
                f"`dbn serve` printed no URL (exit {process.returncode})\n{self.log_tail()}"
            )
        self.url = url
        self.port = int(url.rsplit(":", 1)[1])
        self.wait_for(self._healthy, "the service to answer /healthz")

    def _healthy(self) -> bool:
        assert self.process is not None
        if self.process.poll() is not None:
            pytest.fail(f"`dbn serve` exited with {self.process.returncode}\n{self.log_tail()}")
        try:
            return self.client.get(self.url + "/healthz").status_code == 200
        except httpx.TransportError:
            return False

    def stop(self) -> None:
        """Stop the service as Ctrl-C would (killing it if it hangs), then close its pipe."""
        process, self.process = self.process, None
        if process is None:
            return
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=STOP_TIMEOUT_S)
        if self.pumping is not None:
            self.pumping.join(timeout=STOP_TIMEOUT_S)
        if process.stdout is not None:
            process.stdout.close()

    def restart(self) -> None:
        self.stop()
        self.start()


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[Callable[..., LiveServer]]:
    """Start `dbn serve` on a scenario: ``live_server(scenario, tick_rate=..., env=...)``.

    `scenario` is a built-in name, a path, or a scenario document (dict), which is
    written to the test's temporary folder. Every server started is stopped at the end.
    """
    started: list[LiveServer] = []

    def start(
        scenario: str | dict[str, Any],
        *,
        tick_rate: float = 20.0,
        env: dict[str, str] | None = None,
    ) -> LiveServer:
        folder = tmp_path / f"server-{len(started)}"
        folder.mkdir()
        if isinstance(scenario, dict):
            path = folder / "scenario.json"
            path.write_text(json.dumps(scenario, indent=1), encoding="utf-8")
            scenario = str(path)
        server = LiveServer(folder, scenario, tick_rate, env or {})
        started.append(server)
        server.start()
        return server

    yield start
    for server in started:
        server.stop()
        server.client.close()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """Headless Chromium (Debian's package) driven by Playwright, per test module.

    Not per session: Playwright's sync API keeps its own event loop current while it
    runs, which would break the asyncio-based tests collected after the browser tests.
    """
    if not CHROMIUM.is_file():
        pytest.skip(f"no Chromium at {CHROMIUM} (install Debian's `chromium` package)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(
            executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
        )
        try:
            yield chromium
        finally:
            chromium.close()


@dataclass
class PageProblems:
    """Uncaught errors and dialogs seen on the test's pages."""

    errors: list[str] = field(default_factory=list)
    dialogs: list[str] = field(default_factory=list)


@pytest.fixture
def page_problems() -> PageProblems:
    return PageProblems()


@pytest.fixture
def open_page(browser: Any, page_problems: PageProblems) -> Iterator[Callable[[str], Any]]:
    """``open_page(url)``: a page in a new browser context (its own SSE client)."""
    contexts: list[Any] = []

    def open_(url: str) -> Any:
        context = browser.new_context(viewport={"width": 1360, "height": 900})
        contexts.append(context)
        page = context.new_page()
        page.set_default_timeout(UI_TIMEOUT_MS)
        page.on("pageerror", lambda error: page_problems.errors.append(f"{url}: {error}"))

        def on_dialog(dialog: Any) -> None:
            page_problems.dialogs.append(f"{url}: {dialog.type} {dialog.message!r}")
            dialog.dismiss()

        page.on("dialog", on_dialog)
        page.goto(url)
        return page

    yield open_
    for context in contexts:
        context.close()
    assert not page_problems.errors, f"JavaScript errors: {page_problems.errors}"
    assert not page_problems.dialogs, f"dialogs opened: {page_problems.dialogs}"


@pytest.fixture(scope="session")
def screenshot_dir() -> Path:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    return SCREENSHOTS


# --- scenarios ---------------------------------------------------------------------------

ROOM = "#######\n#R....#\n#.....#\n#...K.#\n#######\n"
"""A small room: the kitchen (K) is a few steps from the robot (R)."""

HALL = (
    "##############\n"
    "#R...........#\n"
    "#............#\n"
    "#....####....#\n"
    "#............#\n"
    "#..........K.#\n"
    "##############\n"
)
"""A larger room, so exploring takes a while and the views keep changing."""


def kitchen_tag(
    goal: str = "Bake Cake", extra: list[dict[str, Any]] | None = None
) -> dict[str, Any]:
    """The kitchen's wireless tag: the goal `goal` and three behaviours that achieve it."""
    return {
        "id": "kitchen",
        "kind": "oven",
        "name": "Kitchen",
        "goals": [{"name": goal, "condition": "Cake Baked", "motivation": 1.0}],
        "behaviours": [
            {
                "name": "Go to Kitchen",
                "preconditions": ["Kitchen Found"],
                "add": ["Near Kitchen"],
                "delete": [],
                "action": {"type": "go_to", "target": "Kitchen"},
            },
            {
                "name": "Heat Oven",
                "preconditions": ["Near Kitchen", "Oven Off"],
                "add": ["Oven On"],
                "delete": ["Oven Off"],
                "action": None,
            },
            {
                "name": "Bake",
                "preconditions": ["Near Kitchen", "Oven On"],
                "add": ["Cake Baked"],
                "delete": [],
                "action": None,
            },
            *(extra or []),
        ],
        "propositions": ["Oven Off"],
    }


def kitchen_scenario(
    *, world_map: str = ROOM, require_approval: bool = False, tag: dict[str, Any] | None = None
) -> dict[str, Any]:
    """A grid scenario: the robot explores (goal `Explore`) until it reads the kitchen's tag.

    Commitment (§4.3.3.4's proposal, `app.agent.agent`) keeps the robot from being trapped
    between exploring and going to the kitchen (figure 5-5).
    """
    return {
        "name": "browser-kitchen",
        "description": "browser tests: the robot finds the kitchen and learns to bake a cake",
        "strategy": "goal_division",
        "options": {"commitment": 1.0},
        "goals": [{"name": "Explore", "condition": "Explored", "motivation": 0.5}],
        "behaviours": [
            {
                "name": "Explore",
                "preconditions": ["Unexplored"],
                "add": ["Explored"],
                "delete": [],
                "action": {"type": "explore"},
            }
        ],
        "world": {
            "map": world_map,
            "require_approval": require_approval,
            "objects": [
                {
                    "id": "kitchen",
                    "name": "Kitchen",
                    "kind": "oven",
                    "marker": "K",
                    "portable": False,
                    "tag": tag or kitchen_tag(),
                }
            ],
        },
        "ticks": 200,
    }


class Scenarios:
    """The scenario builders, for tests (fixture `scenarios`)."""

    ROOM = ROOM
    HALL = HALL
    kitchen_tag = staticmethod(kitchen_tag)
    kitchen = staticmethod(kitchen_scenario)


@pytest.fixture
def scenarios() -> type[Scenarios]:
    return Scenarios
