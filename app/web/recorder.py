"""The recorder: everything the runner writes to the store, in the order the agent
changed, each record atomic, committed in groups.

What is written:

- `record_tick`: one tick (history row, tags read, the goals and behaviours it taught)
  and, every `snapshot_every` ticks, the agent's snapshot (which empties the command
  journal and prunes the history to `history.ticks_kept`); the first tick made after a
  failed one keeps the agent's snapshot from before it (`TickRecord.resumed`);
- `record_command`: a goal command, journalled (``commands``) together with the goal's
  new row, before the command is acknowledged;
- `record_snapshot`: the agent's snapshot alone (at shutdown, `Runner.checkpoint`);
- `open_run` / `new_run`: continue the newest run or start one.

The agent is deterministic from its snapshot: continuing a run restores the snapshot
and replays, in order, the ticks in the history after it and the journalled commands
between them (`replay`), checking each replayed tick against its stored row, then
takes a fresh snapshot. So a run killed at any moment continues from its last written
tick with every learned goal, behaviour and accepted command, while a tick writes one
small history row instead of the whole snapshot (25 KB on ``dbn-cake``).

The writer runs on the event loop: `tick`, `command` and `snapshot` queue their record
and return a future, and one callback per loop iteration writes everything queued since
the last one, in order, in one transaction (group commit: 30 clients PATCHing cost one
commit per iteration, not 30). Records queued under the runner's lock are therefore
written in the order the agent changed, while the lock is released before the write, and
each future resolves only after the commit that holds it, so nothing is acknowledged or
published before it is in the store. When a group fails its records are written again
one transaction each, so only the failing one reports the error. (A writer thread was
measured too: under a loaded machine every hand-over of the GIL between it and the loop
cost more than the SQLite work itself.)
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

from sqlalchemy.orm import Session, sessionmaker

from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec
from app.settings import Settings
from app.store import repository
from app.store.models import CommandRow, GoalRow, TickRow
from app.web.convert import behaviour_records, goal_records, plain_json
from app.web.decisions import STRUCTURE_KINDS, DecisionCapture, compact

if TYPE_CHECKING:
    from app.web.runner import AgentFactory, AgentLike

logger = logging.getLogger(__name__)

T = TypeVar("T")


@dataclasses.dataclass
class Adopted:
    """A run about to become the current one."""

    run_id: int
    scenario: str
    seed: int
    spec: ScenarioSpec
    agent: AgentLike
    tick: int
    goals: list[GoalRow] = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class TickRecord:
    """Everything one tick writes, taken from the agent under the runner's lock."""

    run_id: int
    result: dict[str, Any]
    tags: list[repository.TagRecord]
    goals: list[repository.GoalRecord] | None = None
    """Every goal, when the tick changed or learned one."""
    behaviours: list[repository.BehaviourRecord] | None = None
    """Every behaviour, when the tick learned one."""
    snapshot: dict[str, Any] | None = None
    resumed: dict[str, Any] | None = None
    """The agent's snapshot from before this tick, taken when the tick before it failed:
    kept (as the snapshot of tick − 1) so that replays of this tick and the next start
    from the state the failed tick left, which no replay can reach."""
    network: dict[str, Any] | None = None
    """The network view, when its structure changed (published, not stored)."""
    decision: DecisionCapture | None = None
    """The tick's decision record (`app.web.decisions`), stored with the tick."""

    @property
    def tick(self) -> int:
        return int(self.result["tick"])


@dataclasses.dataclass(frozen=True)
class CommandRecord:
    """A goal command as journalled: applied after `tick`, and the goal it left."""

    run_id: int
    tick: int
    command: str
    goal: repository.GoalRecord
    motivation: float | None = None


@dataclasses.dataclass
class TickWritten:
    """What a tick wrote, for the post-tick hooks."""

    record: TickRecord
    goals: list[GoalRow] | None = None

    @property
    def result(self) -> dict[str, Any]:
        return self.record.result

    @property
    def network(self) -> dict[str, Any] | None:
        return self.record.network


CommandApplier = Callable[[Any, str, str, "float | None"], None]
"""Applies one goal command to an agent (`app.web.commands.apply_goal_command`)."""

MAX_GROUP = 256
"""Most records committed in one transaction."""

GROUP_TICKS = 8
"""Ticks that may wait for one another to share a commit (when the loop runs ahead)."""
GROUP_DELAY = 0.005
"""Longest a group waits for one more tick before it is written (seconds: the wait starts
again with each tick that joins, up to `GROUP_TICKS`, so a loop running flat out commits
groups of eight, each tick then waiting some 10 to 20 ms at most); anything
else queued (a command, a snapshot, opening a run) is written at the next loop iteration
and takes the waiting ticks with it. At 20 ticks/s with clients PATCHing, the commands
that arrive within those 5 ms share the tick's commit: writing each tick at once instead
served fewer PATCHes at a higher p50 (the ``patch30`` case of
`benchmarks/bench_service.py`, repeated against this timing). A tick is published only
after its commit, so a kill -9 loses no published tick: unwritten ones are made again,
identically, by the replay after the restart (module docstring)."""


@dataclasses.dataclass(eq=False)
class _Job:
    """Work for the writer: `write(session)` in a group transaction, or `run()` alone
    (opening runs), and the future to resolve."""

    loop: asyncio.AbstractEventLoop
    future: asyncio.Future[Any]
    write: Callable[[Session], Any] | None = None
    run: Callable[[], Any] | None = None

    def resolve(self, result: Any = None, error: BaseException | None = None) -> None:
        if self.future.done():  # cancelled: nobody waits any more
            return
        if error is not None:
            self.future.set_exception(error)
        else:
            self.future.set_result(result)


def recording(agent: AgentLike) -> AgentLike:
    """`agent`, set to make a decision record every tick when it can (`app.agent`)."""
    if hasattr(agent, "record_decisions"):
        setattr(agent, "record_decisions", True)  # noqa: B010 (not in the AgentLike protocol)
    return agent


def with_overrides(spec: ScenarioSpec, overrides: dict[str, Any] | None) -> ScenarioSpec:
    """`spec` with a fork's ``params`` and ``options`` laid over its own, key by key
    (validated as a scenario's: `ValidationError` names what is wrong)."""
    if not overrides:
        return spec
    params = {**spec.params.model_dump(), **(overrides.get("params") or {})}
    options = {**spec.options.as_dict(), **(overrides.get("options") or {})}
    document = spec.model_dump(mode="json", exclude_none=True)
    return ScenarioSpec.model_validate({**document, "params": params, "options": options})


class Recorder:
    """Writes runs, ticks, commands and snapshots; see the module docstring."""

    def __init__(
        self,
        *,
        settings: Settings,
        sessions: sessionmaker[Session],
        agents: AgentFactory,
        apply_command: CommandApplier,
        on_error: Callable[[str], None],
    ) -> None:
        self.settings = settings
        self.sessions = sessions
        self.agents = agents
        self.apply_command = apply_command
        self.on_error = on_error
        self.commits = 0
        """Transactions committed (a group counts once)."""
        self._pending: list[_Job] = []
        self._flush_handle: asyncio.Handle | None = None
        self._rows: list[dict[str, Any]] | None = None
        """The tick rows of the group being written (inserted together at its end)."""
        self._ticks_waiting = 0
        """Ticks queued since the last flush (their group waits at most `GROUP_DELAY`)."""
        self._flush_due = 0.0
        """When the waiting group is written (loop time): `GROUP_DELAY` after its newest tick."""
        self._structures: dict[tuple[int, str], tuple[Any, int]] = {}
        """(run, kind) → the last structure written and its id (a cache: a miss only
        writes the structure again)."""
        self._behaviours: dict[int, dict[str, repository.BehaviourRecord]] = {}
        """run → name → the behaviour as a tick last wrote it (a cache: a miss only
        writes the behaviour again), so a tick that learns one writes only what changed."""

    # --- the writer -------------------------------------------------------------------

    def _submit(self, job: dict[str, Any], *, tick: bool = False) -> asyncio.Future[Any]:
        loop = asyncio.get_running_loop()
        future: asyncio.Future[Any] = loop.create_future()
        self._pending.append(_Job(loop, future, **job))
        if tick and self._ticks_waiting < GROUP_TICKS - 1:
            self._ticks_waiting += 1
            # the wait starts again from the newest tick: the timer already set, if any,
            # waits on when it fires (one timer per group, not one per tick)
            self._flush_due = loop.time() + GROUP_DELAY
            if self._flush_handle is None:  # a few more ticks may join this group
                self._flush_handle = loop.call_at(self._flush_due, self._flush_later)
            return future
        if self._flush_handle is not None and isinstance(self._flush_handle, asyncio.TimerHandle):
            self._flush_handle.cancel()
            self._flush_handle = None
        if self._flush_handle is None:
            self._flush_handle = loop.call_soon(self._flush)
        return future

    def run(self, work: Callable[[], T]) -> asyncio.Future[T]:
        """Run `work()` in order with the records (it opens its own transactions)."""
        return self._submit({"run": work})

    def write(self, work: Callable[[Session], T]) -> asyncio.Future[T]:
        """Queue `work(session)` for the next group transaction; resolves after commit."""
        return self._submit({"write": work})

    def tick(self, record: TickRecord) -> asyncio.Future[TickWritten]:
        """Queue one tick's record (see `record_tick`)."""
        return self._submit({"write": lambda session: self.record_tick(session, record)}, tick=True)

    def command(self, record: CommandRecord) -> asyncio.Future[None]:
        """Queue one goal command's journal entry (see `record_command`)."""
        return self.write(lambda session: self.record_command(session, record))

    def snapshot(self, run_id: int, tick: int, snapshot: dict[str, Any]) -> asyncio.Future[None]:
        """Queue the agent's snapshot of `tick` (see `record_snapshot`)."""
        return self.write(lambda session: self.record_snapshot(session, run_id, tick, snapshot))

    def flush_soon(self) -> None:
        """Write what is queued at the next loop iteration (a tick someone waits for, e.g.
        a `step`, need not wait for others)."""
        if not self._pending or not isinstance(self._flush_handle, asyncio.TimerHandle):
            return  # nothing waits, or the flush is already due at the next iteration
        self._flush_handle.cancel()
        self._flush_handle = asyncio.get_running_loop().call_soon(self._flush)

    def close(self) -> None:
        """Write what is still queued."""
        self._flush()

    def _flush_later(self) -> None:
        """The group's timer: write now, or wait on until `_flush_due` if a tick joined."""
        loop = asyncio.get_running_loop()
        if loop.time() < self._flush_due:
            self._flush_handle = loop.call_at(self._flush_due, self._flush_later)
            return
        self._flush()

    def _flush(self) -> None:
        """Write everything queued since the last flush, in order: consecutive records in
        one transaction, `run` work alone."""
        if self._flush_handle is not None:
            self._flush_handle.cancel()
        self._flush_handle = None
        self._ticks_waiting = 0
        jobs, self._pending = self._pending, []
        group: list[_Job] = []
        for job in jobs:
            if job.write is not None:
                group.append(job)
                continue
            self._commit(group)
            group = []
            self._run_alone(job)
        self._commit(group)

    def _run_alone(self, job: _Job) -> None:
        assert job.run is not None
        try:
            job.resolve(job.run())
        except Exception as error:
            job.resolve(error=error)

    def _commit(self, group: list[_Job]) -> None:
        if not group:
            return
        try:
            with self.sessions.begin() as session:
                self._rows = []
                try:
                    results = [job.write(session) for job in group if job.write is not None]
                    self._write_rows(session)
                finally:
                    self._rows = None
        except Exception as error:
            self._structures.clear()  # ids written in the failed transaction are gone
            self._behaviours.clear()  # and so are the behaviours it wrote
            if len(group) == 1:
                logger.exception("a write failed")
                group[0].resolve(error=error)
                return
            for job in group:  # again one by one: only the failing record fails
                self._commit([job])
            return
        self.commits += 1
        for job, result in zip(group, results, strict=True):
            job.resolve(result)

    # --- runs -----------------------------------------------------------------------

    def open_run(self) -> Adopted:
        """Continue the newest run, or start one of the configured scenario and seed."""
        return self._continue_run() or self.new_run(self.settings.scenario, self.settings.seed)

    def new_run(self, scenario: str, seed: int) -> Adopted:
        """Start a new run of `scenario` with `seed` (the old run stays in the store)."""
        spec = load_scenario(scenario)
        agent = recording(
            self.agents.create(spec, seed=seed, require_approval=self.settings.require_approval)
        )
        with self.sessions.begin() as session:
            run = repository.create_run(
                session,
                scenario=scenario,
                seed=seed,
                require_approval=self.settings.require_approval,
                snapshot=agent.snapshot(),
                robot=self.settings.robot,
            )
            adopted = self._mirror(session, Adopted(run.id, scenario, seed, spec, agent, 0))
        logger.info("started run %d (%s, seed %d)", adopted.run_id, scenario, seed)
        return adopted

    def fork_run(
        self,
        *,
        scenario: str,
        seed: int,
        require_approval: bool | None,
        spec: ScenarioSpec,
        agent: AgentLike,
        tick: int,
        origin_run_id: int,
        origin_tick: int,
        overrides: dict[str, Any],
    ) -> Adopted:
        """Start a run from `agent` (a changed copy of a past state, `app.web.whatif`)
        after `tick`, its origin and change recorded (the old run stays in the store)."""
        with self.sessions.begin() as session:
            run = repository.create_run(
                session,
                scenario=scenario,
                seed=seed,
                require_approval=require_approval,
                snapshot=agent.snapshot(),
                tick=tick,
                origin_run_id=origin_run_id,
                origin_tick=origin_tick,
                overrides=overrides,
                robot=self.settings.robot,
            )
            adopted = self._mirror(session, Adopted(run.id, scenario, seed, spec, agent, tick))
        logger.info(
            "forked run %d from run %d at tick %d (%s)",
            run.id,
            origin_run_id,
            origin_tick,
            overrides,
        )
        return adopted

    def _wants_new_run(self, run_scenario: str, run_seed: int) -> bool:
        explicit = self.settings.model_fields_set
        return ("scenario" in explicit and self.settings.scenario != run_scenario) or (
            "seed" in explicit and self.settings.seed != run_seed
        )

    def _continue_run(self) -> Adopted | None:
        with self.sessions() as session:
            run = repository.latest_run(session, robot=self.settings.robot)
            if run is None or run.snapshot is None or self._wants_new_run(run.scenario, run.seed):
                return None
            run_id, scenario, seed, tick, snapshot, overrides = (
                run.id,
                run.scenario,
                run.seed,
                run.tick,
                run.snapshot,
                run.overrides,
            )
            commands = repository.journal(session, run_id=run_id)
            ticks = repository.ticks_after(session, run_id=run_id, after=tick, limit=10**9)
        try:
            spec = load_scenario(scenario)
            spec = with_overrides(spec, overrides)
            agent = recording(self.agents.restore(spec, snapshot))
        except Exception as error:
            logger.exception("cannot continue run %d; starting a new one", run_id)
            self.on_error(f"restoring run {run_id}: {error}")
            return None
        now = self.replay(run_id, agent, tick, commands, ticks)
        logger.info(
            "continuing run %d (%s, seed %d) at tick %d (snapshot of tick %d, %d ticks and "
            "%d commands replayed)",
            run_id,
            scenario,
            seed,
            now,
            tick,
            now - tick,
            len(commands),
        )
        with self.sessions.begin() as session:
            if now != tick or commands:
                repository.save_snapshot(
                    session, run_id=run_id, tick=now, snapshot=agent.snapshot()
                )
            return self._mirror(session, Adopted(run_id, scenario, seed, spec, agent, now))

    def replay(
        self,
        run_id: int,
        agent: AgentLike,
        tick: int,
        commands: Sequence[CommandRow],
        ticks: Sequence[TickRow],
    ) -> int:
        """Bring `agent`, restored from the snapshot of `tick`, to the last written tick:
        each journalled command after the tick it followed, each tick of the history
        after the snapshot checked against its row. Returns the tick reached."""
        stored = {row.tick: row for row in ticks}
        last = max([tick, *stored, *(c.tick for c in commands)])
        pending = list(commands)
        while True:
            while pending and pending[0].tick <= tick:
                command = pending.pop(0)
                try:
                    self.apply_command(agent, command.command, command.goal, command.motivation)
                except (KeyError, ValueError) as error:
                    self._diverged(
                        run_id, tick, f"command {command.command} {command.goal!r}: {error}"
                    )
            if tick >= last:
                return tick
            try:
                result = plain_json(agent.tick().as_dict())
            except Exception as error:
                logger.exception("replaying run %d failed at tick %d", run_id, tick + 1)
                self._diverged(run_id, tick + 1, f"{type(error).__name__}: {error}")
                return tick
            tick = int(result["tick"])
            row = stored.get(tick)
            if row is not None:
                position = result.get("position")
                if (row.selected, row.x, row.y) != (
                    result.get("selected"),
                    None if position is None else position[0],
                    None if position is None else position[1],
                ):
                    self._diverged(run_id, tick, "the replayed tick differs from the stored one")

    def _diverged(self, run_id: int, tick: int, detail: str) -> None:
        message = f"replay of run {run_id} diverged at tick {tick}: {detail}"
        logger.error(message)
        self.on_error(message)

    def _mirror(self, session: Session, adopted: Adopted) -> Adopted:
        """Write the agent's goals and behaviours to the store (in the caller's transaction)."""
        agent = adopted.agent
        adopted.goals = repository.sync_goals(
            session, run_id=adopted.run_id, goals=goal_records(agent.goals())
        )
        repository.sync_behaviours(
            session, run_id=adopted.run_id, behaviours=behaviour_records(agent.behaviours())
        )
        return adopted

    # --- ticks, commands, snapshots --------------------------------------------------

    def record_tick(self, session: Session, record: TickRecord) -> TickWritten:
        """Write one tick; with a snapshot, empty the journal and prune the history."""
        result, run_id, tick = record.result, record.run_id, record.tick
        written = TickWritten(record)
        if record.resumed is not None:
            repository.save_snapshot(session, run_id=run_id, tick=tick - 1, snapshot=record.resumed)
        row = repository.tick_values(
            run_id=run_id,
            tick=tick,
            selected=result.get("selected"),
            energies=result.get("energies", {}),
            position=result.get("position"),
            goal_changes=result.get("goal_changes", []),
            record=self._decision_record(session, run_id, tick, record.decision),
        )
        if self._rows is not None:
            self._rows.append(row)  # written with the group's other ticks, one executemany
        else:
            repository.add_ticks(session, [row])
        repository.add_tags(session, run_id=run_id, tick=tick, tags=record.tags)
        if record.goals is not None:
            written.goals = repository.sync_goals(session, run_id=run_id, goals=record.goals)
        if record.behaviours is not None:
            written_before = self._behaviours.setdefault(run_id, {})
            changed = [b for b in record.behaviours if written_before.get(b.name) != b]
            repository.write_behaviours(session, run_id=run_id, behaviours=changed)
            written_before.update((b.name, b) for b in changed)
        if record.snapshot is not None:
            self._write_rows(session)
            repository.save_snapshot(session, run_id=run_id, tick=tick, snapshot=record.snapshot)
            # the history after the snapshot is what a restart replays: never prune it
            keep = self.settings.history.ticks_kept
            if repository.prune_ticks(session, run_id=run_id, keep=keep):
                oldest, _newest = repository.tick_range(session, run_id=run_id)
                if oldest is not None:
                    repository.prune_snapshots(session, run_id=run_id, before=oldest - 1)
        return written

    def _write_rows(self, session: Session) -> None:
        """Insert the group's tick rows queued so far."""
        if self._rows:
            repository.add_ticks(session, self._rows)
            self._rows = []

    def _decision_record(
        self, session: Session, run_id: int, tick: int, decision: DecisionCapture | None
    ) -> dict[str, Any] | None:
        """The tick's compact record, writing each structure that changed (`decisions`)."""
        if decision is None:
            return None
        refs: dict[str, int] = {}
        for kind in STRUCTURE_KINDS:
            data = decision.structure(kind)
            last = self._structures.get((run_id, kind))
            if last is not None and (last[0] is data or last[0] == data):
                refs[kind] = last[1]
                continue
            refs[kind] = repository.add_structure(
                session, run_id=run_id, tick=tick, kind=kind, data=data
            )
            self._structures[(run_id, kind)] = (data, refs[kind])
        return compact(decision, refs)

    def record_command(self, session: Session, record: CommandRecord) -> None:
        """Journal a goal command and write its goal's new state."""
        repository.add_command(
            session,
            run_id=record.run_id,
            tick=record.tick,
            command=record.command,
            goal=record.goal.name,
            motivation=record.motivation,
        )
        repository.update_goal(session, run_id=record.run_id, goal=record.goal)

    def record_snapshot(
        self, session: Session, run_id: int, tick: int, snapshot: dict[str, Any]
    ) -> None:
        """Write the agent's snapshot of `tick` (and empty the journal it includes)."""
        repository.save_snapshot(session, run_id=run_id, tick=tick, snapshot=snapshot)
