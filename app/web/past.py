"""The agent as it was at a past tick, rebuilt from the store: for the iterations of a
stored tick, what-if at a past tick and fork.

A run is deterministic from its snapshot: `agent_before(run, tick)` restores the newest
kept snapshot taken at or before ``tick − 1`` (`SnapshotRow`, one every
``snapshot_every`` ticks and at tick 0) and replays, in order, the ticks after it and the
logged commands (`CommandLogRow`, every command of the run, each after the tick it
followed) up to and including the commands that followed tick − 1. The agent returned
then makes tick ``tick`` exactly as the run did. Nothing of the running service is
touched: the store is only read and the agent is a new object.
"""

from __future__ import annotations

import copy
import json
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec
from app.store import repository
from app.store.db import json_text
from app.store.models import Run, SnapshotRow
from app.web.decisions import STRUCTURE_KINDS, capture, compact, expand
from app.web.recorder import recording, with_overrides

if TYPE_CHECKING:
    from sqlalchemy.orm import Session

    from app.web.deps import ServiceState
    from app.web.runner import AgentLike


class NotRebuildableError(LookupError):
    """The store holds no snapshot (or no run) to rebuild that tick from."""


@dataclass
class Rebuilt:
    """An agent about to make `tick` of `run`, and where it was rebuilt from."""

    run: Run
    spec: ScenarioSpec
    agent: AgentLike
    tick: int
    snapshot_tick: int
    replayed_ticks: int
    replayed_commands: int


def run_spec(run: Run) -> ScenarioSpec:
    """The scenario the run plays, with a fork's params and options laid over it."""
    return with_overrides(load_scenario(run.scenario), run.overrides)


def _run(session: Session, run_id: int, tick: int) -> Run:
    """The run whose `tick` is asked for, or `NotRebuildableError` saying why not."""
    if tick < 1:
        raise NotRebuildableError("ticks are numbered from 1")
    run = repository.get_run(session, run_id=run_id)
    if run is None:
        raise NotRebuildableError(f"no run {run_id}")
    return run


def _base(session: Session, run_id: int, tick: int, purpose: str) -> SnapshotRow:
    """The newest kept snapshot of run `run_id` at or before tick − 1, from which `tick`
    is made again for `purpose`."""
    base = repository.snapshot_before(session, run_id=run_id, tick=tick - 1)
    if base is None:
        raise NotRebuildableError(
            f"no snapshot of run {run_id} at or before tick {tick - 1} is kept to {purpose} from"
        )
    return base


def agent_before(service: ServiceState, run_id: int, tick: int) -> Rebuilt:
    """The agent of run `run_id` just before it made `tick` (module docstring)."""
    with service.sessions() as session:
        run = _run(session, run_id, tick)
        _oldest, newest = repository.tick_range(session, run_id=run_id)
        if newest is None or tick > newest:
            made = "no tick yet" if newest is None else f"ticks up to {newest}"
            raise NotRebuildableError(f"tick {tick} is not stored in run {run_id} ({made})")
        base = _base(session, run_id, tick, f"rebuild tick {tick}")
        commands = repository.command_log(session, run_id=run_id, after_id=base.commands_through)
        snapshot, start = copy.deepcopy(base.snapshot), base.tick
        session.expunge(run)
    spec = run_spec(run)
    agent = service.runner.recorder.agents.restore(spec, snapshot)
    now, applied = start, 0
    pending = list(commands)
    apply = service.runner.recorder.apply_command
    while True:
        while pending and pending[0].tick <= now:
            command = pending.pop(0)
            if command.tick <= tick - 1:
                apply(agent, command.command, command.goal, command.motivation)
                applied += 1
        if now >= tick - 1:
            break
        now = int(agent.tick().as_dict()["tick"])
    return Rebuilt(run, spec, recording(agent), tick, start, now - start, applied)


def iterations_of(service: ServiceState, run_id: int, tick: int) -> dict[str, Any]:
    """Tick `tick` of the run decided again, iteration by iteration up to the selection."""
    with service.sessions() as session:
        if repository.get_run(session, run_id=run_id) is not None:
            if repository.get_tick(session, run_id=run_id, tick=tick) is None:
                raise NotRebuildableError(not_made(service, session, run_id, tick))
    rebuilt = agent_before(service, run_id, tick)
    if hasattr(rebuilt.agent, "record_steps"):
        setattr(rebuilt.agent, "record_steps", True)  # noqa: B010 (not in AgentLike)
    outcome = rebuilt.agent.tick()
    record = getattr(outcome, "record", None)
    if not record:
        raise NotRebuildableError(f"run {run_id}'s agent makes no decision records")
    decision = record["decision"]
    with service.sessions() as session:
        row = repository.get_tick(session, run_id=run_id, tick=tick)
        stored = None if row is None else row.selected
        known = row is not None
    return {
        "tick": tick,
        "run": run_id,
        "selected": decision["selected"],
        "threshold": decision["threshold"],
        "iterations": decision["iterations"],
        "steps": decision["steps"],
        "source": "recomputed",
        "replay": {
            "snapshot_tick": rebuilt.snapshot_tick,
            "ticks": rebuilt.replayed_ticks,
            "commands": rebuilt.replayed_commands,
        },
        "matches_stored": (stored == decision["selected"]) if known else None,
    }


def not_made(service: ServiceState, session: Session, run_id: int, tick: int) -> str:
    """Why the run has no row of `tick`: it failed (and why, when this process saw it),
    or it is not stored."""
    oldest, newest = repository.tick_range(session, run_id=run_id)
    reason = service.runner.failure(run_id, tick)
    if reason is not None:
        return f"tick {tick} of run {run_id} failed ({reason}): it has no decision record"
    stored = "none yet" if oldest is None else f"{oldest} to {newest}"
    gap = oldest is not None and newest is not None and oldest < tick < newest
    why = "; it failed or was not written" if gap else ""
    return f"tick {tick} is not stored in run {run_id} (stored: {stored}){why}"


class ReplayDivergedError(NotRebuildableError):
    """The replay did not make the tick the run stored (the code or the store changed)."""


RECORDS_KEPT = 512
"""Decision records recomputed by replay that `ReplayedRecords` keeps: ten spans of 50
ticks, about 8 MB (a record of ``dbn-cake`` is some 16 KB, as JSON and in memory alike)."""


class ReplayedRecords:
    """The decision records recomputed by replay, by (run, tick), the newest used kept.

    One replay at a time (`lock`): a timeline being scrubbed asks for one tick after
    another, and each replay fills the records of every tick it made."""

    def __init__(self, size: int = RECORDS_KEPT) -> None:
        self.size = size
        self.lock = threading.Lock()
        self._guard = threading.Lock()
        self._records: OrderedDict[tuple[int, int], dict[str, Any]] = OrderedDict()
        self.replays = 0
        """Replays made (each fills up to ``snapshot_every`` records)."""

    def get(self, run_id: int, tick: int) -> dict[str, Any] | None:
        with self._guard:
            record = self._records.get((run_id, tick))
            if record is not None:
                self._records.move_to_end((run_id, tick))
            return record

    def put(self, run_id: int, tick: int, record: dict[str, Any]) -> None:
        with self._guard:
            self._records[(run_id, tick)] = record
            self._records.move_to_end((run_id, tick))
            while len(self._records) > self.size:
                self._records.popitem(last=False)


def replayed_record(service: ServiceState, run_id: int, tick: int) -> dict[str, Any]:
    """The decision record of stored tick `tick` of run `run_id`, recomputed: the answer
    of ``GET /api/ticks/{tick}`` for a tick stored without its record (module docstring of
    `app.web.routes.ticks`). Raises `NotRebuildableError` (`ReplayDivergedError` when the
    replay does not make the stored tick)."""
    records = service.runner.records
    found = records.get(run_id, tick)
    if found is not None:
        return found
    with records.lock:
        found = records.get(run_id, tick)
        if found is None:
            found = _replay_records(service, run_id, tick)
    return found


def _replay_records(service: ServiceState, run_id: int, tick: int) -> dict[str, Any]:
    """Replay run `run_id` from the newest kept snapshot before `tick` to the end of that
    snapshot's span (``snapshot_every`` ticks, the next kept snapshot or the newest stored
    tick), recording every tick, and keep each tick's record; returns the one of `tick`.
    Ending at the next kept snapshot matters after a failed tick: the snapshot the next
    tick kept holds what the failed one changed, which a replay from before cannot make.

    As `agent_before`: each logged command is applied after the tick it followed, so a
    tick's record is taken before the commands that followed it, as the run took it. Each
    replayed tick is checked against its row (selected behaviour, position); the record
    is that of the store's answer: `decisions.compact` and the structures through JSON and
    back, with the row's energies (`decisions.expand`)."""
    with service.sessions() as session:
        run = _run(session, run_id, tick)
        base = _base(session, run_id, tick, f"recompute the record of tick {tick}")
        last = max(tick, base.tick + service.settings.snapshot_every)
        following = repository.next_snapshot_tick(session, run_id=run_id, after=base.tick)
        if following is not None:
            last = max(tick, min(last, following))  # from there on the next one answers
        rows = {
            row.tick: (row.selected, row.x, row.y, row.energies)
            for row in repository.ticks_after(
                session, run_id=run_id, after=base.tick, limit=last - base.tick
            )
        }
        commands = repository.command_log(session, run_id=run_id, after_id=base.commands_through)
        snapshot, now = copy.deepcopy(base.snapshot), base.tick
        session.expunge(run)
    if tick not in rows:
        raise NotRebuildableError(f"tick {tick} is not stored in run {run_id}")
    last = min(last, max(rows))
    agent = recording(service.runner.recorder.agents.restore(run_spec(run), snapshot))
    apply = service.runner.recorder.apply_command
    records = service.runner.records
    records.replays += 1
    pending = list(commands)
    wanted: dict[str, Any] | None = None
    while True:
        while pending and pending[0].tick <= now:
            command = pending.pop(0)
            try:
                apply(agent, command.command, command.goal, command.motivation)
            except (KeyError, ValueError) as error:
                raise ReplayDivergedError(
                    f"replaying run {run_id}: command {command.command} {command.goal!r} "
                    f"after tick {command.tick} was refused ({error})"
                ) from None
        if now >= last:
            break
        try:
            outcome = agent.tick()
        except Exception as error:  # as the run's tick did (a failed tick has no row)
            if wanted is not None:
                break
            raise ReplayDivergedError(
                f"the replay of run {run_id} fails after tick {now} before it reaches tick "
                f"{tick} ({type(error).__name__}: {error})"
            ) from None
        now = int(outcome.as_dict()["tick"])
        stored = rows.get(now)
        if stored is None:
            continue  # not stored (pruned): nothing to check or keep
        position = getattr(outcome, "position", None)
        made = (
            getattr(outcome, "selected", None),
            None if position is None else position[0],
            None if position is None else position[1],
        )
        if made != stored[:3]:
            if wanted is not None:
                break  # the records kept so far were checked tick by tick
            raise ReplayDivergedError(
                f"the replay of run {run_id} does not make its stored tick {now} "
                f"(selected {made[0]!r} at {made[1:]}, stored {stored[0]!r} at {stored[1:3]})"
            )
        decision = capture(agent, outcome)
        if decision is None:
            raise NotRebuildableError(f"run {run_id}'s agent makes no decision records")
        record = json.loads(json_text(compact(decision, {})))
        structures = json.loads(
            json_text({kind: decision.structure(kind) for kind in STRUCTURE_KINDS})
        )
        answer = expand(now, stored[3], record, structures)
        records.put(run_id, now, answer)
        if now == tick:
            wanted = answer
    if wanted is None:
        raise NotRebuildableError(f"tick {tick} of run {run_id} was not made again")
    return wanted
