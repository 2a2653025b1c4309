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
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec
from app.store import repository
from app.store.models import Run
from app.web.recorder import recording, with_overrides

if TYPE_CHECKING:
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


def agent_before(service: ServiceState, run_id: int, tick: int) -> Rebuilt:
    """The agent of run `run_id` just before it made `tick` (module docstring)."""
    if tick < 1:
        raise NotRebuildableError("ticks are numbered from 1")
    with service.sessions() as session:
        run = repository.get_run(session, run_id=run_id)
        if run is None:
            raise NotRebuildableError(f"no run {run_id}")
        _oldest, newest = repository.tick_range(session, run_id=run_id)
        if newest is None or tick > newest:
            made = "no tick yet" if newest is None else f"ticks up to {newest}"
            raise NotRebuildableError(f"tick {tick} is not stored in run {run_id} ({made})")
        base = repository.snapshot_before(session, run_id=run_id, tick=tick - 1)
        if base is None:
            raise NotRebuildableError(
                f"no snapshot of run {run_id} at or before tick {tick - 1} is kept to "
                f"rebuild tick {tick} from"
            )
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
