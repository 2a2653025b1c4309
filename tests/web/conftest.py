"""Fixtures of the web tests: a migrated SQLite file per test, the app with its lifespan
running behind httpx's ASGI transport, a live uvicorn server for SSE streams, an SSE
frame reader, and `ScriptedAgent`, a small scripted agent for the runner's own tests.

`ScriptedAgent` follows the contract of `app.agent.agent.Agent` (tick result
``as_dict``, goal commands, views, snapshot/restore) with a fixed script: the robot
walks east one cell per tick, reads the kitchen's tag at tick 3 (goal `Bake Cake`,
behaviour `Bake`), completes `Bake Cake` at tick 6 unless its motivation is 0, and
raises at the ticks listed in ``fail_at``. It keeps the runner's tests exact; the
tests against the real agent live in `test_real_agent.py`.
"""

from __future__ import annotations

import asyncio
import copy
import json
import shutil
import socket
from collections.abc import AsyncIterator, Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import anyio
import httpx
import pytest
import uvicorn
from fastapi import FastAPI

from app.scenarios.schema import ScenarioSpec
from app.settings import Settings
from app.store.db import make_engine
from app.store.migrate import upgrade
from app.web.app import create_app

SCENARIO = {
    "name": "scripted",
    "description": "a scenario document for the scripted agent of the web tests",
    "goals": [{"name": "Explore", "motivation": 1.0}],
    "behaviours": [{"name": "Move to Unexplored", "add": ["Explored"]}],
    "world": {"map": "fig-4-17"},
}


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


# --- the scripted agent -----------------------------------------------------------


@dataclass
class ScriptedResult:
    data: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        return self.data


@dataclass
class ScriptedAgent:
    """A deterministic stand-in for `Agent` (see the module docstring)."""

    seed: int
    require_approval: bool
    fail_at: frozenset[int] = frozenset()
    tick_no: int = 0
    x: int = 0
    goals_: dict[str, dict[str, Any]] = field(default_factory=dict)
    behaviours_: dict[str, dict[str, Any]] = field(default_factory=dict)
    pending: list[dict[str, Any]] = field(default_factory=list)
    """Changes made by a person between ticks, reported with the next tick (as `Agent`)."""

    def __post_init__(self) -> None:
        if not self.goals_:
            self.goals_ = {
                "Explore": {
                    "name": "Explore",
                    "motivation": 1.0,
                    "status": "active",
                    "source": None,
                }
            }
            self.behaviours_ = {
                "Move to Unexplored": {
                    "name": "Move to Unexplored",
                    "preconditions": [],
                    "add": ["Explored"],
                    "delete": [],
                    "action": {"type": "explore"},
                    "source": None,
                }
            }

    def tick(self) -> ScriptedResult:
        if self.tick_no + 1 in self.fail_at:
            self.fail_at = self.fail_at - {self.tick_no + 1}
            raise RuntimeError(f"scripted failure at tick {self.tick_no + 1}")
        self.tick_no += 1
        self.x += 1
        changes: list[dict[str, str]] = self.pending
        self.pending = []
        learned: dict[str, list[str]] = {"goals": [], "behaviours": []}
        tags_read: list[str] = []
        tags_rejected: list[dict[str, Any]] = []
        network_changed = self.tick_no == 1
        if self.tick_no == 3:
            status = "new" if self.require_approval else "active"
            self.goals_["Bake Cake"] = {
                "name": "Bake Cake",
                "motivation": 1.0,
                "status": status,
                "source": "Kitchen",
            }
            self.behaviours_["Bake"] = {
                "name": "Bake",
                "preconditions": ["Near Kitchen"],
                "add": ["Bake Cake"],
                "delete": [],
                "action": None,
                "source": "Kitchen",
            }
            changes.append({"goal": "Bake Cake", "change": "discovered"})
            learned = {"goals": ["Bake Cake"], "behaviours": ["Bake"]}
            tags_read.append("Kitchen")
            tags_rejected.append({"object": "<script>x</script>", "reason": "not valid JSON"})
            network_changed = True
        cake = self.goals_.get("Bake Cake")
        if (
            self.tick_no >= 6
            and cake is not None
            and cake["status"] == "active"
            and cake["motivation"] > 0
        ):
            cake["status"] = "completed"
            changes.append({"goal": "Bake Cake", "change": "completed"})
            network_changed = True
        energies = {name: float(self.tick_no + i) for i, name in enumerate(self.behaviours_)}
        selected = max(energies, key=lambda n: energies[n])
        return ScriptedResult(
            {
                "tick": self.tick_no,
                "selected": selected,
                "energies": energies,
                "position": [self.x, 0],
                "path": [[self.x + 1, 0]],
                "state": ["Hand Empty"],
                "goal_changes": changes,
                "learned": learned,
                "tags_read": tags_read,
                "tags_rejected": tags_rejected,
                "network_changed": network_changed,
                "contributions": {},
            }
        )

    def _goal(self, name: str) -> dict[str, Any]:
        return self.goals_[name]  # KeyError for an unknown goal, as the contract says

    def _user(self, name: str, change: str) -> None:
        goal = self._goal(name)
        goal["version"] = int(goal.get("version", 1)) + 1
        self.pending.append({"goal": name, "change": change, "origin": "user"})

    def set_motivation(self, name: str, value: float) -> None:
        goal = self._goal(name)
        goal["motivation"] = value
        if goal["status"] == "cancelled" and value > 0:
            goal["status"] = "active"
        self._user(name, "changed")

    def approve(self, name: str, motivation: float | None = None) -> None:
        goal = self._goal(name)
        if goal["status"] != "new":
            raise ValueError(f"goal {name!r} is {goal['status']}, not new")
        if motivation is not None:
            goal["motivation"] = motivation
        goal["status"] = "active"
        self._user(name, "approved")

    def cancel(self, name: str) -> None:
        goal = self._goal(name)
        if goal["status"] not in ("new", "active"):
            raise ValueError(f"goal {name!r} is {goal['status']}, not new or active")
        goal["status"] = "cancelled"
        self._user(name, "cancelled")

    def restart(self, name: str) -> None:
        goal = self._goal(name)
        if goal["status"] not in ("completed", "failed", "cancelled"):
            raise ValueError(f"goal {name!r} is {goal['status']}, not completed/failed/cancelled")
        goal["status"] = "active"
        self._user(name, "restarted")

    def _in_network(self, name: str) -> bool:
        if name != "Bake":
            return True
        cake = self.goals_["Bake Cake"]
        return bool(cake["status"] == "active" and cake["motivation"] > 0)

    def goals(self) -> list[dict[str, Any]]:
        return [dict(g) for g in self.goals_.values()]

    def behaviours(self) -> list[dict[str, Any]]:
        return [{**b, "in_network": self._in_network(b["name"])} for b in self.behaviours_.values()]

    def network(self) -> dict[str, Any]:
        nodes = [{"id": b, "type": "behaviour", "energy": 1.0} for b in self.behaviours_]
        links = [
            {"type": "goal", "source": g, "target": "Bake", "proposition": g, "goals": [g]}
            for g in self.goals_
            if g == "Bake Cake"
        ]
        return {"nodes": nodes, "links": links}

    def world(self) -> dict[str, Any]:
        return {
            "width": 4,
            "height": 1,
            "memory": ["1110"],
            "robot": {"position": [self.x, 0]},
            "path": [[self.x + 1, 0]],
            "objects": [{"id": "Kitchen", "position": [3, 0]}],
        }

    def state(self) -> list[str]:
        return ["Hand Empty"]

    def tag_raw(self, object_id: str) -> str | None:
        if object_id == "Kitchen":
            return json.dumps({"id": "Kitchen", "goals": ["Bake Cake"]})
        return None

    def snapshot(self) -> dict[str, Any]:
        return copy.deepcopy(
            {
                "seed": self.seed,
                "require_approval": self.require_approval,
                "tick": self.tick_no,
                "x": self.x,
                "goals": self.goals_,
                "behaviours": self.behaviours_,
                "pending": self.pending,
            }
        )


@dataclass
class ScriptedAgents:
    """The agent factory the tests hand to `create_app`; it keeps the agents it built."""

    fail_at: frozenset[int] = frozenset()
    built: list[ScriptedAgent] = field(default_factory=list)
    restored: int = 0

    def create(
        self, spec: ScenarioSpec, *, seed: int, require_approval: bool | None
    ) -> ScriptedAgent:
        agent = ScriptedAgent(
            seed=seed, require_approval=bool(require_approval), fail_at=self.fail_at
        )
        self.built.append(agent)
        return agent

    def restore(self, spec: ScenarioSpec, snapshot: dict[str, Any]) -> ScriptedAgent:
        data = copy.deepcopy(snapshot)
        agent = ScriptedAgent(
            seed=data["seed"],
            require_approval=data["require_approval"],
            tick_no=data["tick"],
            x=data["x"],
            goals_=data["goals"],
            behaviours_=data["behaviours"],
            pending=data["pending"],
        )
        self.built.append(agent)
        self.restored += 1
        return agent


# --- database and settings ----------------------------------------------------------


@pytest.fixture(scope="session")
def migrated_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One SQLite file migrated to head; tests copy it instead of migrating again."""
    path = tmp_path_factory.mktemp("template") / "template.db"
    engine = make_engine(f"sqlite:///{path}")
    try:
        upgrade(engine)
    finally:
        engine.dispose()
    return path


@pytest.fixture
def database_url(tmp_path: Path, migrated_template: Path) -> str:
    """A fresh, migrated SQLite file for this test."""
    path = tmp_path / "dbn.db"
    shutil.copyfile(migrated_template, path)
    return f"sqlite:///{path}"


@pytest.fixture
def scenario_path(tmp_path: Path) -> str:
    path = tmp_path / "scripted.json"
    path.write_text(json.dumps(SCENARIO))
    return str(path)


@pytest.fixture
def make_settings(database_url: str, scenario_path: str) -> Callable[..., Settings]:
    """Settings for a paused service on this test's database and the scripted scenario."""

    def make(**overrides: Any) -> Settings:
        values: dict[str, Any] = {
            "database_url": database_url,
            "scenario": scenario_path,
            "start_running": False,
            "tick_rate": 50.0,
        }
        values.update(overrides)
        return Settings(**values)

    return make


# --- running the app ------------------------------------------------------------------


@dataclass
class Service:
    """A running app and a client talking to it in-process."""

    app: FastAPI
    client: httpx.AsyncClient
    agents: ScriptedAgents

    def url(self, name: str, **params: Any) -> str:
        return str(self.app.url_path_for(name, **params))


ServiceFactory = Callable[..., Any]


@pytest.fixture
async def start_service() -> AsyncIterator[Callable[..., Any]]:
    """``async with start_service(settings) as service``: the app with its lifespan."""
    from contextlib import asynccontextmanager

    @asynccontextmanager
    async def start(
        settings: Settings, agents: ScriptedAgents | None = None
    ) -> AsyncIterator[Service]:
        agents = agents or ScriptedAgents()
        app = create_app(settings, agents=agents)
        async with app.router.lifespan_context(app):
            transport = httpx.ASGITransport(app=app)
            async with httpx.AsyncClient(
                transport=transport, base_url="http://127.0.0.1"
            ) as client:
                yield Service(app, client, agents)

    yield start


@pytest.fixture
async def service(
    start_service: Callable[..., Any], make_settings: Callable[..., Settings]
) -> AsyncIterator[Service]:
    """The service, paused, on a fresh database with the scripted agent."""
    async with start_service(make_settings()) as running:
        yield running


# --- a live server for event streams --------------------------------------------------


@dataclass
class LiveServer:
    app: FastAPI
    base_url: str
    agents: ScriptedAgents

    def url(self, name: str, **params: Any) -> str:
        return self.base_url + str(self.app.url_path_for(name, **params))


@pytest.fixture
async def start_live_server() -> AsyncIterator[Callable[..., Any]]:
    """``async with start_live_server(settings) as live``: uvicorn on 127.0.0.1, any port."""
    from contextlib import asynccontextmanager

    @asynccontextmanager
    async def start(
        settings: Settings, agents: ScriptedAgents | None = None, *, real: bool = False
    ) -> AsyncIterator[LiveServer]:
        """`real`: the real agent (`app.agent`) instead of the scripted one."""
        agents = agents or ScriptedAgents()
        app = create_app(settings, agents=None if real else agents)
        sock = socket.create_server(("127.0.0.1", 0))
        port = sock.getsockname()[1]
        config = uvicorn.Config(
            app, log_level="warning", lifespan="on", timeout_graceful_shutdown=2
        )
        server = uvicorn.Server(config)
        task = asyncio.create_task(server.serve(sockets=[sock]))
        try:
            with anyio.fail_after(10):
                while not server.started:
                    if task.done():
                        task.result()
                    await asyncio.sleep(0.01)
            yield LiveServer(app, f"http://127.0.0.1:{port}", agents)
        finally:
            server.should_exit = True
            with anyio.fail_after(10):
                await task
            sock.close()

    yield start


# --- reading event streams ------------------------------------------------------------


@dataclass
class Frame:
    """One server-sent event as read from the wire."""

    event: str
    id: int | None
    data: Any


class SSEReader:
    """Reads frames from a streaming httpx response (pings, comments skipped)."""

    def __init__(self, response: httpx.Response) -> None:
        self._lines = response.aiter_lines()

    async def next(self) -> Frame:
        fields: dict[str, list[str]] = {}
        while True:
            line = await self._lines.__anext__()
            if line == "":
                if "data" in fields or "event" in fields:
                    event_id = fields.get("id", [None])[-1]
                    return Frame(
                        event=fields.get("event", ["message"])[-1],
                        id=None if event_id is None else int(event_id),
                        data=json.loads("\n".join(fields.get("data", []))),
                    )
                fields = {}
                continue
            if line.startswith(":"):
                continue
            name, _, value = line.partition(":")
            fields.setdefault(name, []).append(value[1:] if value.startswith(" ") else value)

    async def until(self, predicate: Callable[[Frame], bool]) -> Frame:
        while True:
            frame = await self.next()
            if predicate(frame):
                return frame

    async def collect(self, predicate: Callable[[Frame], bool]) -> list[Frame]:
        """Frames up to and including the first one satisfying `predicate`."""
        frames = []
        while True:
            frame = await self.next()
            frames.append(frame)
            if predicate(frame):
                return frames


@pytest.fixture
def sse_reader() -> Iterator[Callable[[httpx.Response], SSEReader]]:
    yield SSEReader


@pytest.fixture
def scripted_agents() -> type[ScriptedAgents]:
    """The scripted agent factory class, e.g. ``scripted_agents(fail_at=frozenset({2}))``."""
    return ScriptedAgents
