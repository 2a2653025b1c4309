"""The runner: the background tick loop that drives the agent, and the lock.

One `Runner` owns the agent of the current run. `start` continues or starts a run
(`Recorder.open_run`) and starts the loop task; the loop ticks at the configured rate
while running; `stop` ends it. A tick runs ``agent.tick()`` in a worker thread under
`lock`, is written by the `Recorder` (the store's only writer) and is then handed to the
post-tick hooks (the `Publisher` publishes ``tick``, ``goal`` and ``network`` events). A
failing tick is logged and counted and the loop goes on; `/healthz` reports the count,
the last error and the last tick time.

The commands that steer the runner (`app.web.commands`) take the same `asyncio.Lock`
as a tick, so they never interleave with one.

On start the runner continues the newest run in the store (restoring the agent from its
snapshot, so the tick counter continues), unless the settings explicitly name another
scenario or seed (``--scenario``/``--seed``, ``DBN_SCENARIO``/``DBN_SEED``): then, and
when there is no run yet, it starts a new run.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any, Protocol

from sqlalchemy.orm import Session, sessionmaker

from app.scenarios.loader import builtin_names
from app.scenarios.schema import ScenarioSpec
from app.settings import Settings
from app.store.models import GoalRow
from app.web.broadcaster import Broadcaster
from app.web.convert import goal_view, jsonable, tick_event_data
from app.web.publisher import Publisher
from app.web.recorder import Adopted, Recorder, TickWritten

logger = logging.getLogger(__name__)

MAX_TICK_RATE = 1_000.0


class TickResultLike(Protocol):
    """What `Agent.tick()` returns."""

    def as_dict(self) -> dict[str, Any]: ...


class AgentLike(Protocol):
    """The agent interface the runner drives (`app.agent.agent.Agent`)."""

    def tick(self) -> TickResultLike: ...
    def set_motivation(self, name: str, value: float) -> Any: ...
    def approve(self, name: str) -> Any: ...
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


TickHook = Callable[[TickWritten], None]
"""Called after each tick is written (on the event loop, in tick order)."""


class Runner:
    """The tick loop, its lock and the current run; see the module docstring."""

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
        self.broadcaster = broadcaster
        self.recorder = Recorder(
            settings=settings,
            sessions=sessions,
            agents=agents or DefaultAgentFactory(),
            on_error=self.record_error,
        )
        self.publisher = Publisher(self, broadcaster)
        self.hooks: list[TickHook] = [self.publisher.tick_written]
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
        self.adopt(await asyncio.to_thread(self.recorder.open_run))
        self._stop.clear()
        self._task = asyncio.create_task(self._loop(), name="dbn-runner")
        self._task.add_done_callback(self._loop_ended)

    def _loop_ended(self, task: asyncio.Task[None]) -> None:
        if self._stop.is_set():
            return
        reason = "cancelled" if task.cancelled() else repr(task.exception())
        logger.error("the runner loop ended unexpectedly (%s); /healthz reports it", reason)
        self.record_error(f"runner loop ended: {reason}")

    async def stop(self) -> None:
        """Ask the loop to stop and wait for it (a tick in progress finishes first)."""
        self._stop.set()
        self._wake.set()
        if self._task is not None:
            # a loop that already ended (it never should) must not fail the shutdown
            await asyncio.gather(self._task, return_exceptions=True)

    def wake(self) -> None:
        """Let the loop re-read `running` and `tick_rate` now."""
        self._wake.set()

    def adopt(self, adopted: Adopted) -> None:
        """Make a run the current one (after its transaction committed)."""
        self._agent = adopted.agent
        self.spec = adopted.spec
        self.run_id = adopted.run_id
        self.scenario = adopted.scenario
        self.seed = adopted.seed
        self.tick = adopted.tick
        self.set_goal_rows(adopted.goals)
        self._last_tick = None

    async def _loop(self) -> None:
        logger.info("runner loop started")
        while not self._stop.is_set():
            started = asyncio.get_running_loop().time()
            delay: float | None = None
            if self.running:
                try:
                    await self.tick_once(only_if_running=True)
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

    def record_error(self, message: str) -> None:
        self.error_count += 1
        self.last_error = message

    async def tick_once(self, *, only_if_running: bool = False) -> dict[str, Any] | None:
        """One tick under the lock, written and handed to the hooks; None when it failed
        (or, with `only_if_running`, when the runner was paused or stopped meanwhile)."""
        async with self.lock:
            if only_if_running and (not self.running or self._stop.is_set()):
                return None
            try:
                written = await asyncio.to_thread(self._tick_and_record)
            except Exception as error:
                logger.exception("tick failed (run %d after tick %d)", self.run_id, self.tick)
                self.record_error(f"{type(error).__name__}: {error}")
                return None
            self.tick = int(written.result["tick"])
            self.last_tick_at = self.clock()
            if written.goals is not None:
                self.set_goal_rows(written.goals)
            self._last_tick = tick_event_data(written.result)
            for hook in self.hooks:
                hook(written)
            return written.result

    def _tick_and_record(self) -> TickWritten:
        agent = self.agent
        result = jsonable(agent.tick().as_dict())
        network = jsonable(agent.network()) if result.get("network_changed") else None
        return self.recorder.record_tick(self.run_id, result, agent, network)

    # --- goals of the run ---------------------------------------------------------

    def set_goal_rows(self, rows: list[GoalRow]) -> None:
        self._goals = {row.name: row for row in rows}

    def goal_row(self, name: str) -> GoalRow | None:
        return self._goals.get(name)

    def goal_name(self, goal_id: int) -> str | None:
        """The name of the current run's goal with this id, or None."""
        return next((r.name for r in self._goals.values() if r.id == goal_id), None)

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
