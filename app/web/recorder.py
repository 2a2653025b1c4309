"""The recorder: everything the runner writes to the store, one transaction each.

`open_run` continues the newest run (restoring the agent from its snapshot) or starts a
new one and mirrors its goals and behaviours; `record_tick` writes one tick (history
row, tags read, goals and behaviours learned, the agent's snapshot, an occasional
pruning of the history); `record_command` writes what a goal command changed. The
runner is the store's only writer and calls these in the order the agent changed.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from sqlalchemy.orm import Session, sessionmaker

from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec
from app.settings import Settings
from app.store import repository
from app.store.models import GoalRow
from app.web.convert import behaviour_records, goal_records, tag_records

if TYPE_CHECKING:
    from app.web.runner import AgentFactory, AgentLike

logger = logging.getLogger(__name__)

PRUNE_EVERY = 100
"""Ticks between two prunings of the tick history to `history.ticks_kept`."""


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


@dataclasses.dataclass
class TickWritten:
    """What a tick wrote, for the events published after it."""

    result: dict[str, Any]
    goals: list[GoalRow] | None = None
    network: dict[str, Any] | None = None


class Recorder:
    """Writes runs, ticks and commands; see the module docstring."""

    def __init__(
        self,
        *,
        settings: Settings,
        sessions: sessionmaker[Session],
        agents: AgentFactory,
        on_error: Callable[[str], None],
    ) -> None:
        self.settings = settings
        self.sessions = sessions
        self.agents = agents
        self.on_error = on_error
        self._ticks_since_prune = 0

    # --- runs -----------------------------------------------------------------------

    def open_run(self) -> Adopted:
        """Continue the newest run, or start one of the configured scenario and seed."""
        with self.sessions.begin() as session:
            return self._continue_run(session) or self._new_run(
                session, self.settings.scenario, self.settings.seed
            )

    def new_run(self, scenario: str, seed: int) -> Adopted:
        """Start a new run of `scenario` with `seed` (the old run stays in the store)."""
        with self.sessions.begin() as session:
            return self._new_run(session, scenario, seed)

    def _wants_new_run(self, run_scenario: str, run_seed: int) -> bool:
        explicit = self.settings.model_fields_set
        return ("scenario" in explicit and self.settings.scenario != run_scenario) or (
            "seed" in explicit and self.settings.seed != run_seed
        )

    def _continue_run(self, session: Session) -> Adopted | None:
        run = repository.latest_run(session)
        if run is None or run.snapshot is None or self._wants_new_run(run.scenario, run.seed):
            return None
        try:
            spec = load_scenario(run.scenario)
            agent = self.agents.restore(spec, run.snapshot)
        except Exception as error:
            logger.exception("cannot continue run %d; starting a new one", run.id)
            self.on_error(f"restoring run {run.id}: {error}")
            return None
        logger.info(
            "continuing run %d (%s, seed %d) at tick %d", run.id, run.scenario, run.seed, run.tick
        )
        return self._mirror(session, Adopted(run.id, run.scenario, run.seed, spec, agent, run.tick))

    def _new_run(self, session: Session, scenario: str, seed: int) -> Adopted:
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
        self._ticks_since_prune = 0
        return self._mirror(session, Adopted(run.id, scenario, seed, spec, agent, 0))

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

    # --- ticks and commands ---------------------------------------------------------

    def record_tick(
        self, run_id: int, result: dict[str, Any], agent: AgentLike, network: Any
    ) -> TickWritten:
        """Write the tick `result` of `agent` (history, tags, goals, behaviours, snapshot)."""
        learned = result.get("learned") or {}
        goals_changed = bool(result.get("goal_changes") or learned.get("goals"))
        behaviours_changed = bool(learned.get("behaviours"))
        snapshot = agent.snapshot()
        tick = int(result["tick"])
        written = TickWritten(result=result, network=network)
        with self.sessions.begin() as session:
            repository.add_tick(
                session,
                run_id=run_id,
                tick=tick,
                selected=result.get("selected"),
                energies=result.get("energies", {}),
                position=result.get("position"),
                goal_changes=result.get("goal_changes", []),
            )
            repository.add_tags(session, run_id=run_id, tick=tick, tags=tag_records(result, agent))
            if goals_changed:
                written.goals = repository.sync_goals(
                    session, run_id=run_id, goals=goal_records(agent.goals())
                )
            if behaviours_changed:
                repository.sync_behaviours(
                    session, run_id=run_id, behaviours=behaviour_records(agent.behaviours())
                )
            repository.save_snapshot(session, run_id=run_id, tick=tick, snapshot=snapshot)
            self._ticks_since_prune += 1
            if self._ticks_since_prune >= PRUNE_EVERY:
                self._ticks_since_prune = 0
                repository.prune_ticks(
                    session, run_id=run_id, keep=self.settings.history.ticks_kept
                )
        return written

    def record_command(self, run_id: int, tick: int, agent: AgentLike) -> list[GoalRow]:
        """Write what a goal command changed (goals, behaviours, snapshot); the goal rows."""
        with self.sessions.begin() as session:
            rows = repository.sync_goals(session, run_id=run_id, goals=goal_records(agent.goals()))
            repository.sync_behaviours(
                session, run_id=run_id, behaviours=behaviour_records(agent.behaviours())
            )
            repository.save_snapshot(session, run_id=run_id, tick=tick, snapshot=agent.snapshot())
        return rows
