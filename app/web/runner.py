"""The runner: the background tick loop that drives the agent, persists and publishes.

One `Runner` owns the agent of the current run. Its loop ticks at the configured rate
while running; each tick runs ``agent.tick()`` in a worker thread, writes the tick in
one transaction (history row, tags read, goals and behaviours learned, the agent's
snapshot; the loop is the store's only writer), and then publishes ``tick``, ``goal``
and ``network`` events on the broadcaster. A failing tick is logged and counted and the
loop goes on; `/healthz` reports the count, the last error and the last tick time.

REST commands that touch the agent (goal motivation, approve, cancel, restart, step,
reset) take the same `asyncio.Lock` as a tick, so they never interleave with one; a
command's result is persisted (snapshot included) before it returns, so a restart right
after it keeps it.

On start the runner continues the newest run in the store (restoring the agent from its
snapshot, so the tick counter continues), unless the settings explicitly name another
scenario or seed (``--scenario``/``--seed``, ``DBN_SCENARIO``/``DBN_SEED``): then, and
when there is no run yet, it starts a new run.
"""

from __future__ import annotations

import asyncio
import dataclasses
import enum
import json
import logging
import math
from collections.abc import Callable, Mapping, Sequence
from datetime import UTC, datetime
from typing import Any, Protocol

from pydantic import BaseModel
from sqlalchemy.orm import Session, sessionmaker

from app.engine.vocabulary import GoalStatus
from app.scenarios.loader import builtin_names, load_scenario
from app.scenarios.schema import ScenarioSpec
from app.settings import Settings
from app.store import repository
from app.store.models import GoalRow
from app.web.broadcaster import Broadcaster

logger = logging.getLogger(__name__)

PRUNE_EVERY = 100
"""Ticks between two prunings of the tick history to `history.ticks_kept`."""

MAX_TICK_RATE = 1_000.0


class TickResultLike(Protocol):
    """What `Agent.tick()` returns."""

    def as_dict(self) -> dict[str, Any]: ...


class AgentLike(Protocol):
    """The agent interface the runner drives (`app.agent.agent.Agent`)."""

    def tick(self) -> TickResultLike: ...
    def set_motivation(self, name: str, value: float) -> Any: ...
    def approve(self, name: str, motivation: float | None = None) -> Any: ...
    def cancel(self, name: str) -> Any: ...
    def restart(self, name: str) -> Any: ...
    def goals(self) -> Any: ...
    def behaviours(self) -> Any: ...
    def network(self) -> Any: ...
    def world(self) -> Any: ...
    def state(self) -> Any: ...
    def tag_raw(self, object_id: str) -> str | None: ...
    def snapshot(self) -> dict[str, Any]: ...


class AgentFactory(Protocol):
    """Builds an agent for a scenario, or restores one from a snapshot."""

    def create(
        self, spec: ScenarioSpec, *, seed: int, require_approval: bool | None
    ) -> AgentLike: ...
    def restore(self, spec: ScenarioSpec, snapshot: dict[str, Any]) -> AgentLike: ...


class DefaultAgentFactory:
    """The real agent of `app.agent` (imported when first used)."""

    def create(self, spec: ScenarioSpec, *, seed: int, require_approval: bool | None) -> AgentLike:
        from app.agent.agent import Agent

        agent: AgentLike = Agent.from_scenario(spec, seed=seed, require_approval=require_approval)
        return agent

    def restore(self, spec: ScenarioSpec, snapshot: dict[str, Any]) -> AgentLike:
        from app.agent.agent import Agent

        agent: AgentLike = Agent.restore(spec, snapshot)
        return agent


class StaleGoalError(Exception):
    """An If-Match version that is not the goal's current one; carries the current goal."""

    def __init__(self, goal: dict[str, Any]) -> None:
        super().__init__(f"goal {goal['name']!r} is at version {goal['version']}")
        self.goal = goal


class GoalNotFoundError(LookupError):
    """No goal with this id in the current run."""


class ScenarioNotAllowedError(ValueError):
    """A reset named a scenario that is neither built in nor the configured one."""


def jsonable(value: Any) -> Any:
    """`value` as plain JSON data: dataclasses, pydantic models, enums, tuples, sets."""
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable(dataclasses.asdict(value))
    if isinstance(value, enum.Enum):
        return jsonable(value.value)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (set, frozenset)):
        return sorted((jsonable(v) for v in value), key=str)
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, datetime):
        return value.isoformat()
    return value


def _source(view: Mapping[str, Any]) -> str | None:
    """The object whose tag taught a goal or behaviour: the ``source`` of `Agent.goals()`
    and `Agent.behaviours()` views (None for the scenario's own)."""
    source = view.get("source")
    return None if source is None else str(source)


def goal_records(views: Any) -> list[repository.GoalRecord]:
    """The agent's goal views as store records."""
    records = []
    for view in jsonable(views):
        records.append(
            repository.GoalRecord(
                name=str(view["name"]),
                motivation=float(view["motivation"]),
                status=GoalStatus(view["status"]),
                source_tag=_source(view),
                reason=view.get("reason"),
                version=int(view.get("version", 1)),
            )
        )
    return records


def behaviour_records(views: Any) -> list[repository.BehaviourRecord]:
    """The agent's behaviour views as store records."""
    records = []
    for view in jsonable(views):
        records.append(
            repository.BehaviourRecord(
                name=str(view["name"]),
                preconditions=list(view.get("preconditions", [])),
                add=list(view.get("add", [])),
                delete=list(view.get("delete", [])),
                action=view.get("action"),
                source_tag=_source(view),
            )
        )
    return records


def behaviour_view(view: Mapping[str, Any]) -> dict[str, Any]:
    """A behaviour as GET /api/behaviours shows it."""
    return {
        "name": str(view["name"]),
        "preconditions": list(view.get("preconditions", [])),
        "add": list(view.get("add", [])),
        "delete": list(view.get("delete", [])),
        "action": view.get("action"),
        "source": _source(view),
        "in_network": bool(view.get("in_network", False)),
    }


MAX_RAW_TAG_BYTES = 64_000
"""A tag's raw content is stored up to this size; a larger one is stored as a note."""


def raw_tag(agent: AgentLike, object_id: str) -> Any:
    """The raw content of an object's tag as the robot read it, for the store.

    The text of `Agent.tag_raw(object_id)`, stored as the JSON value it holds, or as
    text when it is not JSON (a broken tag); None when the agent knows no tag for the
    object. Content above `MAX_RAW_TAG_BYTES` is replaced by
    ``{"truncated": true, "bytes": n}``.
    """
    try:
        text = agent.tag_raw(object_id)
    except Exception:  # the raw copy is a record only; never fail a tick for it
        logger.exception("cannot read back the tag of %r for the store", object_id)
        return None
    if text is None:
        return None
    try:
        raw = jsonable(json.loads(text))
    except ValueError:
        raw = text
    size = len(json.dumps(raw, default=str).encode())
    return {"truncated": True, "bytes": size} if size > MAX_RAW_TAG_BYTES else raw


def tag_records(result: Mapping[str, Any], agent: AgentLike) -> list[repository.TagRecord]:
    """Tags read (accepted) and rejected at a tick, as store records.

    `result` is `Agent.tick().as_dict()`: ``tags_read`` lists object ids, ``tags_rejected``
    ``{object, reason}`` entries.
    """
    records = [
        repository.TagRecord(name, raw_tag(agent, name), accepted=True)
        for name in result["tags_read"]
    ]
    for rejected in result["tags_rejected"]:
        name = rejected["object"]
        records.append(
            repository.TagRecord(
                name, raw_tag(agent, name), accepted=False, reason=rejected["reason"]
            )
        )
    return records


def goal_view(row: GoalRow) -> dict[str, Any]:
    """A goal as the API and the `goal` event show it."""
    return {
        "id": row.id,
        "name": row.name,
        "motivation": row.motivation,
        "status": row.status.value,
        "source": row.source_tag,
        "reason": row.reason,
        "version": row.version,
    }


def tick_event_data(result: Mapping[str, Any]) -> dict[str, Any]:
    """The payload of a `tick` event."""
    return {
        "tick": result.get("tick"),
        "selected": result.get("selected"),
        "energies": result.get("energies", {}),
        "position": result.get("position"),
        "path": result.get("path", []),
        "state": result.get("state", []),
        "learned": result.get("learned", {"goals": [], "behaviours": []}),
        "contributions": result.get("contributions", []),
    }


@dataclasses.dataclass
class _Adopted:
    """A run about to become the current one."""

    run_id: int
    scenario: str
    seed: int
    spec: ScenarioSpec
    agent: AgentLike
    tick: int
    goals: list[GoalRow] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class _Persisted:
    """What a tick or command wrote, for the events published after it."""

    result: dict[str, Any] | None = None
    goals: list[GoalRow] | None = None
    network: dict[str, Any] | None = None


class Runner:
    """The tick loop and the commands that steer it; see the module docstring."""

    def __init__(
        self,
        *,
        settings: Settings,
        sessions: sessionmaker[Session],
        broadcaster: Broadcaster,
        agents: AgentFactory | None = None,
        clock: Callable[[], datetime] = lambda: datetime.now(UTC),
    ) -> None:
        self.settings = settings
        self.sessions = sessions
        self.broadcaster = broadcaster
        self.agents: AgentFactory = agents or DefaultAgentFactory()
        self.clock = clock
        self.lock = asyncio.Lock()
        self.running = settings.start_running
        self.tick_rate = settings.tick_rate
        self.error_count = 0
        self.last_error: str | None = None
        self.last_tick_at: datetime | None = None
        self.tick = 0
        self.run_id = 0
        self.scenario = settings.scenario
        self.seed = settings.seed
        self.spec: ScenarioSpec | None = None
        self._agent: AgentLike | None = None
        self._goals: dict[str, GoalRow] = {}
        self._last_tick: dict[str, Any] | None = None
        self._wake = asyncio.Event()
        self._stop = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        self._ticks_since_prune = 0

    # --- life cycle ---------------------------------------------------------------

    @property
    def agent(self) -> AgentLike:
        if self._agent is None:
            raise RuntimeError("the runner has not started")
        return self._agent

    @property
    def alive(self) -> bool:
        """The loop task runs (False before start, after stop, or if it ever died)."""
        return self._task is not None and not self._task.done()

    async def start(self) -> None:
        """Continue or start a run, then start the loop task."""
        await asyncio.to_thread(self._open_run)
        self._stop.clear()
        self._task = asyncio.create_task(self._loop(), name="dbn-runner")
        self._task.add_done_callback(self._loop_ended)

    def _loop_ended(self, task: asyncio.Task[None]) -> None:
        if self._stop.is_set():
            return
        reason = "cancelled" if task.cancelled() else repr(task.exception())
        logger.error("the runner loop ended unexpectedly (%s); /healthz reports it", reason)
        self._record_error(f"runner loop ended: {reason}")

    async def stop(self) -> None:
        """Ask the loop to stop and wait for it (a tick in progress finishes first)."""
        self._stop.set()
        self._wake.set()
        if self._task is not None:
            # a loop that already ended (it never should) must not fail the shutdown
            await asyncio.gather(self._task, return_exceptions=True)

    def _wants_new_run(self, run_scenario: str, run_seed: int) -> bool:
        explicit = self.settings.model_fields_set
        return ("scenario" in explicit and self.settings.scenario != run_scenario) or (
            "seed" in explicit and self.settings.seed != run_seed
        )

    def _open_run(self) -> None:
        with self.sessions.begin() as session:
            adopted = self._continue_run(session) or self._new_run(
                session, self.settings.scenario, self.settings.seed
            )
        self._apply(adopted)

    def _continue_run(self, session: Session) -> _Adopted | None:
        run = repository.latest_run(session)
        if run is None or run.snapshot is None or self._wants_new_run(run.scenario, run.seed):
            return None
        try:
            spec = load_scenario(run.scenario)
            agent = self.agents.restore(spec, run.snapshot)
        except Exception as error:
            logger.exception("cannot continue run %d; starting a new one", run.id)
            self._record_error(f"restoring run {run.id}: {error}")
            return None
        logger.info(
            "continuing run %d (%s, seed %d) at tick %d", run.id, run.scenario, run.seed, run.tick
        )
        return self._mirror(
            session, _Adopted(run.id, run.scenario, run.seed, spec, agent, run.tick)
        )

    def _new_run(self, session: Session, scenario: str, seed: int) -> _Adopted:
        spec = load_scenario(scenario)
        agent = self.agents.create(spec, seed=seed, require_approval=self.settings.require_approval)
        run = repository.create_run(
            session,
            scenario=scenario,
            seed=seed,
            require_approval=self.settings.require_approval,
            snapshot=agent.snapshot(),
        )
        logger.info("started run %d (%s, seed %d)", run.id, scenario, seed)
        return self._mirror(session, _Adopted(run.id, scenario, seed, spec, agent, 0))

    def _mirror(self, session: Session, adopted: _Adopted) -> _Adopted:
        """Write the agent's goals and behaviours to the store (in the caller's transaction)."""
        agent = adopted.agent
        adopted.goals = repository.sync_goals(
            session, run_id=adopted.run_id, goals=goal_records(agent.goals())
        )
        repository.sync_behaviours(
            session, run_id=adopted.run_id, behaviours=behaviour_records(agent.behaviours())
        )
        return adopted

    def _apply(self, adopted: _Adopted) -> None:
        """Make a run the current one (after its transaction committed)."""
        self._agent = adopted.agent
        self.spec = adopted.spec
        self.run_id = adopted.run_id
        self.scenario = adopted.scenario
        self.seed = adopted.seed
        self.tick = adopted.tick
        self._goals = {row.name: row for row in adopted.goals}
        self._last_tick = None
        self._ticks_since_prune = 0

    async def _loop(self) -> None:
        logger.info("runner loop started")
        while not self._stop.is_set():
            started = asyncio.get_running_loop().time()
            delay: float | None = None
            if self.running:
                try:
                    async with self.lock:
                        if self.running and not self._stop.is_set():
                            await self._tick_locked()
                except Exception:
                    logger.exception("runner loop iteration failed")
                elapsed = asyncio.get_running_loop().time() - started
                delay = max(0.0, 1.0 / self.tick_rate - elapsed)
            self._wake.clear()
            if self._stop.is_set():
                break
            try:
                await asyncio.wait_for(self._wake.wait(), delay)
            except TimeoutError:
                pass
        logger.info("runner loop stopped")

    # --- ticking ------------------------------------------------------------------

    def _record_error(self, message: str) -> None:
        self.error_count += 1
        self.last_error = message

    async def _tick_locked(self) -> dict[str, Any] | None:
        """One tick; the caller holds the lock. None when the tick failed."""
        try:
            persisted = await asyncio.to_thread(self._tick_and_persist)
        except Exception as error:
            logger.exception("tick failed (run %d after tick %d)", self.run_id, self.tick)
            self._record_error(f"{type(error).__name__}: {error}")
            return None
        self._publish_tick(persisted)
        return persisted.result

    def _tick_and_persist(self) -> _Persisted:
        agent = self.agent
        result = jsonable(agent.tick().as_dict())
        learned = result.get("learned") or {}
        goals_changed = bool(result.get("goal_changes") or learned.get("goals"))
        behaviours_changed = bool(learned.get("behaviours"))
        network = jsonable(agent.network()) if result.get("network_changed") else None
        snapshot = agent.snapshot()
        tick = int(result["tick"])
        persisted = _Persisted(result=result, network=network)
        with self.sessions.begin() as session:
            repository.add_tick(
                session,
                run_id=self.run_id,
                tick=tick,
                selected=result.get("selected"),
                energies=result.get("energies", {}),
                position=result.get("position"),
                goal_changes=result.get("goal_changes", []),
            )
            repository.add_tags(
                session, run_id=self.run_id, tick=tick, tags=tag_records(result, agent)
            )
            if goals_changed:
                persisted.goals = repository.sync_goals(
                    session, run_id=self.run_id, goals=goal_records(agent.goals())
                )
            if behaviours_changed:
                repository.sync_behaviours(
                    session, run_id=self.run_id, behaviours=behaviour_records(agent.behaviours())
                )
            repository.save_snapshot(session, run_id=self.run_id, tick=tick, snapshot=snapshot)
            self._ticks_since_prune += 1
            if self._ticks_since_prune >= PRUNE_EVERY:
                self._ticks_since_prune = 0
                repository.prune_ticks(
                    session, run_id=self.run_id, keep=self.settings.history.ticks_kept
                )
        return persisted

    def _publish_tick(self, persisted: _Persisted) -> None:
        result = persisted.result
        assert result is not None
        self.tick = int(result["tick"])
        self.last_tick_at = self.clock()
        if persisted.goals is not None:
            self._goals = {row.name: row for row in persisted.goals}
        data = tick_event_data(result)
        self._last_tick = data
        self.broadcaster.publish("tick", data)
        for change in result.get("goal_changes", []):
            if change.get("origin") == "user":
                continue  # published when the command was applied
            row = self._goals.get(str(change.get("goal")))
            if row is not None:
                self.broadcaster.publish(
                    "goal", {"change": change.get("change"), "goal": goal_view(row)}
                )
        if persisted.network is not None:
            self.broadcaster.publish("network", persisted.network)

    # --- views --------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        """The runner's state as GET /api/runner and the `runner` event show it."""
        return {
            "tick": self.tick,
            "running": self.running,
            "scenario": self.scenario,
            "seed": self.seed,
            "tick_rate": self.tick_rate,
            "run_id": self.run_id,
        }

    def scenarios(self) -> list[str]:
        """The scenarios a reset may name: the built-ins and the configured one."""
        names = builtin_names()
        if self.settings.scenario not in names:
            names.append(self.settings.scenario)
        return names

    def health(self) -> dict[str, Any]:
        """Liveness of the loop, the last tick time and the error count."""
        return {
            "ok": self.alive,
            "tick": self.tick,
            "last_tick_at": None if self.last_tick_at is None else self.last_tick_at.isoformat(),
            "error_count": self.error_count,
            "last_error": self.last_error,
            "running": self.running,
            "clients": self.broadcaster.client_count,
        }

    def goals(self) -> list[dict[str, Any]]:
        """Every goal of the run as the `goal` event shows it, in the order learned."""
        return [goal_view(row) for row in sorted(self._goals.values(), key=lambda r: r.id)]

    async def view(self, name: str) -> Any:
        """One of the agent's views (`behaviours`, `network`, `world`, `state`), consistent
        with the last tick."""
        async with self.lock:
            return self._view(name)

    def _view(self, name: str) -> Any:
        views: dict[str, Callable[[], Any]] = {
            "behaviours": self.agent.behaviours,
            "network": self.agent.network,
            "world": self.agent.world,
            "state": self.agent.state,
        }
        return jsonable(views[name]())

    def snapshot_locked(self) -> dict[str, Any]:
        """The `snapshot` event's payload; the caller holds the lock."""
        return {
            "runner": self.status(),
            "goals": self.goals(),
            "network": self._view("network"),
            "world": self._view("world"),
            "behaviours": self._view("behaviours"),
            "tick": self._last_tick,
        }

    # --- runner commands ----------------------------------------------------------

    def _publish_runner(self) -> None:
        self.broadcaster.publish(
            "runner", select_keys(self.status(), ("running", "tick_rate", "scenario", "seed"))
        )

    async def pause(self) -> dict[str, Any]:
        """Stop ticking (a tick in progress finishes)."""
        async with self.lock:
            if self.running:
                self.running = False
                self._publish_runner()
        return self.status()

    async def resume(self) -> dict[str, Any]:
        """Tick again at the configured rate."""
        async with self.lock:
            if not self.running:
                self.running = True
                self._wake.set()
                self._publish_runner()
        return self.status()

    async def step(self) -> dict[str, Any] | None:
        """One tick now, whether running or paused; None when the tick failed."""
        async with self.lock:
            return await self._tick_locked()

    async def set_tick_rate(self, rate: float) -> dict[str, Any]:
        """Change the ticks per second, effective from the next tick."""
        if not (math.isfinite(rate) and 0 < rate <= MAX_TICK_RATE):
            raise ValueError(f"tick_rate must be a number above 0 and at most {MAX_TICK_RATE}")
        async with self.lock:
            self.tick_rate = rate
            self._wake.set()
            self._publish_runner()
        return self.status()

    async def reset(self, scenario: str, seed: int) -> dict[str, Any]:
        """Start a new run of `scenario` with `seed` (the old run stays in the store)."""
        if scenario not in self.scenarios():
            raise ScenarioNotAllowedError(
                f"unknown scenario {scenario!r}; available: {', '.join(self.scenarios())}"
            )
        async with self.lock:

            def create() -> _Adopted:
                with self.sessions.begin() as session:
                    return self._new_run(session, scenario, seed)

            self._apply(await asyncio.to_thread(create))
            self._publish_runner()
            self.broadcaster.publish("snapshot", self.snapshot_locked())
        return self.status()

    # --- goal commands (§3.4, §3.5, §5.1.3) --------------------------------------

    async def goal_command(
        self,
        goal_id: int,
        command: str,
        motivation: float | None = None,
        version: int | None = None,
    ) -> dict[str, Any]:
        """Apply `command` (motivation, approve, cancel, restart) to the goal with this id.

        Raises `GoalNotFoundError` for an id not in the current run and `ValueError`
        (from the agent) for a command the goal's status does not allow.
        """
        changes = {
            "motivation": "changed",
            "approve": "approved",
            "cancel": "cancelled",
            "restart": "restarted",
        }
        async with self.lock:
            name = next((r.name for r in self._goals.values() if r.id == goal_id), None)
            if name is None:
                raise GoalNotFoundError(goal_id)
            if version is not None and self._goals[name].version != version:
                raise StaleGoalError(goal_view(self._goals[name]))
            agent = self.agent
            try:
                if command == "motivation":
                    assert motivation is not None
                    agent.set_motivation(name, motivation)
                elif command == "approve":
                    agent.approve(name, motivation)
                elif command == "cancel":
                    agent.cancel(name)
                elif command == "restart":
                    agent.restart(name)
                else:
                    raise ValueError(f"unknown goal command {command!r}")
            except KeyError:
                raise GoalNotFoundError(goal_id) from None
            await asyncio.to_thread(self._persist_command)
            row = self._goals[name]
            self.broadcaster.publish("goal", {"change": changes[command], "goal": goal_view(row)})
            return goal_view(row)

    def _persist_command(self) -> None:
        agent = self.agent
        with self.sessions.begin() as session:
            rows = repository.sync_goals(
                session, run_id=self.run_id, goals=goal_records(agent.goals())
            )
            repository.sync_behaviours(
                session, run_id=self.run_id, behaviours=behaviour_records(agent.behaviours())
            )
            repository.save_snapshot(
                session, run_id=self.run_id, tick=self.tick, snapshot=agent.snapshot()
            )
        self._goals = {row.name: row for row in rows}


def select_keys(data: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """The entries of `data` whose key is in `keys`."""
    return {k: data[k] for k in keys if k in data}
