"""The runner: the background tick loop that drives the agent, and the lock.

One `Runner` owns the agent of the current run. `start` continues or starts a run
(`Recorder.open_run`) and starts the loop task; the loop ticks at the configured rate
while running; `stop` ends it and writes the agent's snapshot. A tick runs
``agent.tick()`` under `lock` and takes from the agent what the store needs
(`TickRecord`); the lock is released, the `Recorder` (the store's only writer) writes
it, and then the post-tick hooks run (the `Publisher` publishes ``tick``,
``goal`` and ``network`` events). A failing tick is logged and counted and the loop goes
on; `/healthz` reports the count, the last error and the last tick time.

The commands that steer the runner (`app.web.commands`) take the same `asyncio.Lock`
to change the agent, so they never interleave with a tick, and release it before their
write is awaited.

On start the runner continues the newest run in the store (restoring the agent from its
snapshot and replaying what followed, so the tick counter continues), unless the
settings explicitly name another scenario or seed (``--scenario``/``--seed``,
``DBN_SCENARIO``/``DBN_SEED``): then, and when there is no run yet, it starts a new run.
"""

from __future__ import annotations

import asyncio
import logging
from collections import OrderedDict, deque
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any, Protocol

from sqlalchemy.orm import Session, sessionmaker

from app.engine import kernels
from app.scenarios.loader import builtin_names
from app.scenarios.schema import ScenarioSpec
from app.settings import Settings
from app.store.models import GoalRow
from app.web.broadcaster import Broadcaster
from app.web.convert import (
    behaviour_records,
    goal_records,
    goal_view,
    jsonable,
    plain_json,
    tag_records,
    tick_event_data,
)
from app.web.decisions import capture as capture_decision
from app.web.publisher import Publisher
from app.web.recorder import Adopted, Recorder, TickRecord, TickWritten

logger = logging.getLogger(__name__)

MAX_TICK_RATE = 1_000.0

MAX_TICKS_WRITING = 8
"""Ticks the loop runs ahead of the store: while the recorder writes them, the next ticks
are computed (their records are then committed together); events are published only
for written ticks."""

FAILURES_KEPT = 256
"""Failed ticks whose reason `Runner.failure` remembers."""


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


class AgentLock:
    """Mutual exclusion on the agent for ticks, commands and views, on one event loop.

    As `asyncio.Lock`, except that a release wakes every waiter at once: a command holds
    the lock only between two awaits, so the commands that queued during a tick all run
    in the next loop iteration, instead of one per iteration (30 PATCHing clients behind
    one tick would otherwise hold the next tick back by 30 iterations).
    """

    def __init__(self) -> None:
        self._locked = False
        self._free = asyncio.Event()
        self._free.set()

    def locked(self) -> bool:
        return self._locked

    async def acquire(self) -> None:
        while self._locked:
            await self._free.wait()
        self._locked = True
        self._free.clear()

    def release(self) -> None:
        if not self._locked:
            raise RuntimeError("release of an unlocked AgentLock")
        self._locked = False
        self._free.set()

    async def __aenter__(self) -> None:
        await self.acquire()

    async def __aexit__(self, *_exc: object) -> None:
        self.release()


def _settle(future: asyncio.Future[bool], value: bool) -> None:
    if not future.done():
        future.set_result(value)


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
        from app.web.commands import apply_goal_command

        self.recorder = Recorder(
            settings=settings,
            sessions=sessions,
            agents=agents or DefaultAgentFactory(),
            apply_command=apply_goal_command,
            on_error=self.record_error,
        )
        self.publisher = Publisher(self, broadcaster)
        from app.web.control import Controller

        self.control = Controller(self)
        """Breakpoints, force and forbid (`app.web.control`)."""
        from app.web.past import ReplayedRecords

        self.records = ReplayedRecords()
        """Decision records recomputed by replay (`app.web.past.replayed_record`)."""
        self.hooks: list[TickHook] = [self.publisher.tick_written, self.control.tick_written]
        self.clock = clock
        self.lock = AgentLock()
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
        self.agent_tick = 0
        """The agent's own tick count (ahead of `tick` while a tick is being written)."""
        self._goals: dict[str, dict[str, Any]] = {}
        self._last_tick: dict[str, Any] | None = None
        self._since_snapshot = 0
        self.snapshot_due = False
        """Take a snapshot at the next tick (a write failed: the store is behind)."""
        self.resume_due = False
        """A tick failed since the last one made: keep the agent's snapshot from before the
        next tick (`TickRecord.resumed`), which replays of the ticks after it start from."""
        self.failures: OrderedDict[tuple[int, int], str] = OrderedDict()
        """Why ticks failed, by (run, tick), the newest `FAILURES_KEPT` (not stored)."""
        self._writing: deque[asyncio.Future[bool]] = deque()
        """The ticks being written, oldest first (each done once written and published)."""
        self._wake = asyncio.Event()
        self._napping: asyncio.Future[bool] | None = None
        """What the loop awaits between ticks (`_nap`), resolved early by `wake`."""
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
        self.adopt(await self.recorder.run(self.recorder.open_run))
        if getattr(self.agent, "uses_compiled_loops", False):  # now, not on the loop
            await asyncio.to_thread(kernels.warm)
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
        """Stop the loop (a tick in progress finishes first), write the agent's snapshot
        and finish every queued write."""
        self._stop.set()
        self.wake()
        if self._task is not None:
            # a loop that already ended (it never should) must not fail the shutdown
            await asyncio.gather(self._task, return_exceptions=True)
        await self.settled()
        if self._agent is not None:
            try:
                await self.checkpoint()
            except Exception:
                logger.exception("cannot write the snapshot at shutdown")
        self.recorder.close()

    async def checkpoint(self) -> None:
        """Write the agent's snapshot now (the journal and the history stay replayable)."""
        async with self.lock:
            snapshot = await asyncio.to_thread(self.agent.snapshot)
            written = self.recorder.snapshot(self.run_id, self.agent_tick, snapshot)
            self._since_snapshot = 0
        await written

    def wake(self) -> None:
        """Let the loop re-read `running` and `tick_rate` now."""
        self._wake.set()
        if self._napping is not None:
            _settle(self._napping, True)

    def adopt(self, adopted: Adopted) -> None:
        """Make a run the current one (after its transaction committed).

        Its agent makes decision records only with ``history.store_records``: otherwise
        the store keeps none and ``GET /api/ticks/{tick}`` recomputes them by replay
        (`app.web.past.replayed_record`), which takes the record's cost off every tick."""
        if hasattr(adopted.agent, "record_decisions"):
            setattr(  # noqa: B010 (not in the AgentLike protocol)
                adopted.agent, "record_decisions", self.settings.history.store_records
            )
        self._agent = adopted.agent
        self.spec = adopted.spec
        self.run_id = adopted.run_id
        self.scenario = adopted.scenario
        self.seed = adopted.seed
        self.tick = adopted.tick
        self.agent_tick = adopted.tick
        self.set_goal_rows(adopted.goals)
        self._last_tick = None
        self._since_snapshot = 0
        self.snapshot_due = False
        self.resume_due = False

    async def _loop(self) -> None:
        """Tick on a fixed schedule, one tick every ``1 / tick_rate`` seconds: a late tick
        moves the schedule on (no burst to catch up), timer overshoot does not add up."""
        logger.info("runner loop started")
        clock = asyncio.get_running_loop().time
        due = clock()
        while not self._stop.is_set():
            delay: float | None = None
            if self.running:
                if clock() >= due:
                    try:
                        await self._room_to_write()
                        await self.tick_once(only_if_running=True, wait=False)
                    except Exception:
                        logger.exception("runner loop iteration failed")
                    due = max(due + 1.0 / self.tick_rate, clock() - 0.5 / self.tick_rate)
                delay = max(0.0, due - clock())
            self._wake.clear()
            if self._stop.is_set():
                break
            if await self._nap(delay):
                due = min(due, clock() + 1.0 / self.tick_rate)  # resumed or a new rate
        logger.info("runner loop stopped")

    async def _nap(self, delay: float | None) -> bool:
        """Wait `delay` seconds (None: until woken) or until `wake`; True when woken.

        One future and one timer, where ``wait_for(event.wait(), delay)`` made a task per
        tick (and with a delay of 0, as when the loop runs behind, cancelled it and waited
        for the cancellation too)."""
        if self._wake.is_set():
            return True
        if delay is not None and delay <= 0:
            await asyncio.sleep(0)  # behind schedule: let the rest of the loop run, no timer
            return self._wake.is_set()
        loop = asyncio.get_running_loop()
        napping: asyncio.Future[bool] = loop.create_future()
        self._napping = napping
        timer = None if delay is None else loop.call_later(delay, _settle, napping, False)
        try:
            return await napping
        finally:
            self._napping = None
            if timer is not None:
                timer.cancel()

    # --- ticking ------------------------------------------------------------------

    def record_error(self, message: str) -> None:
        self.error_count += 1
        self.last_error = message

    async def tick_once(
        self, *, only_if_running: bool = False, wait: bool = True
    ) -> dict[str, Any] | None:
        """One tick: the agent ticks under the lock, the tick is written after the lock is
        released, then the hooks run. Returns the tick's result, None when it failed (or,
        with `only_if_running`, when the runner was paused or stopped meanwhile).

        With `wait` False it returns once the tick is queued for writing; the write and
        the hooks finish in the background (`settled` waits for them), so the loop's next
        ticks overlap the write (up to `MAX_TICKS_WRITING`).
        """
        async with self.lock:
            if only_if_running and (not self.running or self._stop.is_set()):
                return None
            run_id = self.run_id
            try:
                record = self._advance()
            except Exception as error:
                logger.exception("tick failed (run %d after tick %d)", run_id, self.agent_tick)
                self.record_error(f"{type(error).__name__}: {error}")
                self._failed(run_id, f"{type(error).__name__}: {error}")
                return None
            finished: asyncio.Future[bool] = asyncio.get_running_loop().create_future()
            self.recorder.tick(record).add_done_callback(
                lambda pending: self._finish(pending, finished, run_id)
            )
            self._writing.append(finished)
        if not wait:
            return record.result
        self.recorder.flush_soon()
        return record.result if await asyncio.shield(finished) else None

    def _finish(
        self, pending: asyncio.Future[TickWritten], finished: asyncio.Future[bool], run_id: int
    ) -> None:
        """Publish a written tick (a callback of its write: the writes resolve in tick
        order and their callbacks run in that order, so ticks are published in order)."""
        if pending.cancelled():
            error: BaseException | None = asyncio.CancelledError("the write was cancelled")
        else:
            error = pending.exception()
        if error is not None:
            logger.error("writing a tick of run %d failed", run_id, exc_info=error)
            self.record_error(f"writing a tick: {type(error).__name__}: {error}")
            self.snapshot_due = True
            finished.set_result(False)
            return
        try:
            if run_id == self.run_id:  # not a tick of a run a reset replaced meanwhile
                self._tick_written(pending.result())
        finally:
            finished.set_result(True)

    def _failed(self, run_id: int, reason: str) -> None:
        """Remember why the tick failed; the next tick keeps the snapshot before it (a
        failed tick may have changed the agent, and a replay cannot go through it)."""
        self.resume_due = True
        tick = int(getattr(self.agent, "tick_count", self.agent_tick + 1))
        self.failures[(run_id, tick)] = reason
        while len(self.failures) > FAILURES_KEPT:
            self.failures.popitem(last=False)

    def failure(self, run_id: int, tick: int) -> str | None:
        """Why tick `tick` of run `run_id` failed, if this process saw it fail."""
        return self.failures.get((run_id, tick))

    async def _room_to_write(self) -> None:
        """Wait until fewer than `MAX_TICKS_WRITING` ticks are being written."""
        while True:
            while self._writing and self._writing[0].done():
                self._writing.popleft()
            if len(self._writing) < MAX_TICKS_WRITING:
                return
            await asyncio.wait([self._writing[0]])

    async def settled(self) -> None:
        """Wait until the newest tick is written and published."""
        if self._writing and not self._writing[-1].done():
            await asyncio.wait([self._writing[-1]])  # written in order: the newest is last

    def _advance(self) -> TickRecord:
        """Tick the agent and take what the store needs (lock held).

        On the event loop, not in a worker thread: the agent is pure Python, so a thread
        gains no parallelism, and measured under load (`benchmarks/bench_service.py`) its
        GIL hand-overs held the lock longer and halved the tick rate with 30 PATCHing
        clients."""
        agent = self.agent
        resumed = agent.snapshot() if self.resume_due else None
        outcome = agent.tick()
        result = plain_json(outcome.as_dict())
        self.agent_tick = int(result["tick"])
        self.resume_due = False
        if result.get("breakpoints"):
            self.running = False  # a breakpoint fired: no tick after this one (app.web.control)
        learned = result.get("learned") or {}
        goals_changed = bool(result.get("goal_changes") or learned.get("goals"))
        self._since_snapshot += 1
        snapshot = None
        if self.snapshot_due or self._since_snapshot >= self.settings.snapshot_every:
            snapshot = agent.snapshot()
            self._since_snapshot = 0
            self.snapshot_due = False
        return TickRecord(
            run_id=self.run_id,
            result=result,
            tags=tag_records(result, agent),
            goals=goal_records(agent.goals()) if goals_changed else None,
            behaviours=(
                behaviour_records(agent.behaviours()) if learned.get("behaviours") else None
            ),
            snapshot=snapshot,
            resumed=resumed,
            network=jsonable(agent.network()) if result.get("network_changed") else None,
            decision=capture_decision(agent, outcome),
        )

    def _tick_written(self, written: TickWritten) -> None:
        self.tick = max(self.tick, written.record.tick)
        self.last_tick_at = self.clock()
        if written.goals is not None:
            self.set_goal_rows(written.goals)
        self._last_tick = tick_event_data(written.result)
        for hook in self.hooks:
            try:
                hook(written)
            except Exception:  # a subscriber's failure must not stop the robot
                logger.exception("post-tick hook failed")

    # --- goals of the run ---------------------------------------------------------

    def set_goal_rows(self, rows: list[GoalRow]) -> None:
        self._goals = {row.name: goal_view(row) for row in rows}

    def set_goal(self, view: dict[str, Any]) -> None:
        """Keep a goal's view after a command wrote it."""
        self._goals[str(view["name"])] = view

    def goal(self, name: str) -> dict[str, Any] | None:
        """The goal's view as last written (None before its first write)."""
        return self._goals.get(name)

    def goal_name(self, goal_id: int) -> str | None:
        """The name of the current run's goal with this id, or None."""
        return next((g["name"] for g in self._goals.values() if g["id"] == goal_id), None)

    @property
    def last_tick(self) -> dict[str, Any] | None:
        """The last published ``tick`` event's data (None before the first tick)."""
        return self._last_tick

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
            "robot": self.settings.robot,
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
        return sorted(self._goals.values(), key=lambda g: int(g["id"]))

    async def view(self, name: str) -> Any:
        """One of the agent's views (`behaviours`, `network`, `world`, `state`), as of the
        last change (one copy shared by every reader until the next tick or command)."""
        return getattr(await self.publisher.views(), name)

    def capture_views(self) -> dict[str, Any]:
        """The agent's views as it returns them (fresh data); the caller holds the lock."""
        agent = self.agent
        return {
            "network": agent.network(),
            "world": agent.world(),
            "behaviours": agent.behaviours(),
            "state": agent.state(),
        }
