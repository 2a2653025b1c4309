"""The commands that steer the runner, each under `Runner.lock` so none interleaves with
a tick: pause, resume, step, tick rate, reset, and the goal commands of §3.4, §3.5 and
§5.1.3 (motivation, approve, cancel, restart).

A goal command changes the agent under the lock and queues its journal entry there (so
it is written in the order the agent changed), then releases the lock and waits for the
write: it is acknowledged only once it is in the store, so a restart right after it,
even a kill -9, keeps it. A reset builds and writes the new run without the lock and
takes it only to swap the run in.
"""

from __future__ import annotations

import math
from typing import Any

from app.store.repository import GoalRecord
from app.web.control import CONTROL_COMMANDS, apply_control_command
from app.web.convert import goal_record_view, goal_records
from app.web.recorder import CommandRecord
from app.web.runner import MAX_TICK_RATE, Runner

GOAL_CHANGES = {
    "motivation": "changed",
    "approve": "approved",
    "cancel": "cancelled",
    "restart": "restarted",
}
"""The `goal` event's ``change`` after each goal command."""


class GoalNotFoundError(LookupError):
    """No goal with this id in the current run."""


class ScenarioNotAllowedError(ValueError):
    """A reset named a scenario that is neither built in nor the configured one."""


class CommandNotSavedError(RuntimeError):
    """The command was applied but could not be written to the store."""


class StaleGoalError(Exception):
    """An If-Match version that is not the goal's current one; carries the current goal."""

    def __init__(self, goal: dict[str, Any]) -> None:
        super().__init__(f"goal {goal['name']!r} is at version {goal['version']}")
        self.goal = goal


# --- runner commands ----------------------------------------------------------------


async def pause(runner: Runner) -> dict[str, Any]:
    """Stop ticking (a tick in progress finishes, and is written, first)."""
    async with runner.lock:
        if runner.running:
            runner.running = False
            runner.publisher.runner_changed()
    await runner.settled()
    return runner.status()


async def resume(runner: Runner) -> dict[str, Any]:
    """Tick again at the configured rate."""
    async with runner.lock:
        if not runner.running:
            runner.running = True
            runner.wake()
            runner.publisher.runner_changed()
    return runner.status()


async def step(runner: Runner) -> dict[str, Any] | None:
    """One tick now, whether running or paused; None when the tick failed."""
    return await runner.tick_once()


async def set_tick_rate(runner: Runner, rate: float) -> dict[str, Any]:
    """Change the ticks per second, effective from the next tick."""
    if not (math.isfinite(rate) and 0 < rate <= MAX_TICK_RATE):
        raise ValueError(f"tick_rate must be a number above 0 and at most {MAX_TICK_RATE}")
    async with runner.lock:
        runner.tick_rate = rate
        runner.wake()
        runner.publisher.runner_changed()
    return runner.status()


async def reset(runner: Runner, scenario: str, seed: int) -> dict[str, Any]:
    """Start a new run of `scenario` with `seed` (the old run stays in the store)."""
    if scenario not in runner.scenarios():
        raise ScenarioNotAllowedError(
            f"unknown scenario {scenario!r}; available: {', '.join(runner.scenarios())}"
        )
    adopted = await runner.recorder.run(lambda: runner.recorder.new_run(scenario, seed))
    async with runner.lock:
        runner.adopt(adopted)
        runner.publisher.runner_changed()
    await runner.publisher.snapshot_to_all()
    return runner.status()


# --- goal commands (§3.4, §3.5, §5.1.3) ----------------------------------------------


def apply_goal_command(agent: Any, command: str, name: str, motivation: float | None) -> None:
    """Apply one goal command to the agent (KeyError: unknown goal; ValueError: refused);
    the journal's control commands go to `app.web.control.apply_control_command`."""
    if command in CONTROL_COMMANDS:
        apply_control_command(agent, command, name, motivation)
    elif command == "motivation":
        if motivation is None:
            raise ValueError("a motivation command needs a motivation")
        agent.set_motivation(name, motivation)
    elif command == "approve":
        agent.approve(name, motivation)
    elif command == "cancel":
        agent.cancel(name)
    elif command == "restart":
        agent.restart(name)
    else:
        raise ValueError(f"unknown goal command {command!r}")


async def goal_command(
    runner: Runner,
    goal_id: int,
    command: str,
    motivation: float | None = None,
    version: int | None = None,
) -> dict[str, Any]:
    """Apply `command` (motivation, approve, cancel, restart) to the goal with this id.

    Raises `GoalNotFoundError` for an id not in the current run, `StaleGoalError` when
    `version` (an If-Match) is not the goal's current version, `ValueError` (from the
    agent) for a command the goal's status does not allow and `CommandNotSavedError`
    when the store could not take it.
    """
    async with runner.lock:
        name = runner.goal_name(goal_id)
        if name is None:
            raise GoalNotFoundError(goal_id)
        agent = runner.agent
        if version is not None:
            try:
                current = _goal_record(agent, name)
            except StopIteration:
                raise GoalNotFoundError(goal_id) from None
            if current.version != version:
                raise StaleGoalError(goal_record_view(goal_id, current))
        try:
            apply_goal_command(agent, command, name, motivation)
        except KeyError:
            raise GoalNotFoundError(goal_id) from None
        goal = _goal_record(agent, name)
        record = CommandRecord(runner.run_id, runner.agent_tick, command, goal, motivation)
        written = runner.recorder.command(record)
    try:
        await written
    except Exception as error:
        runner.snapshot_due = True  # the agent has it: the next tick's snapshot keeps it
        runner.record_error(f"writing a goal command: {type(error).__name__}: {error}")
        raise CommandNotSavedError(f"the {command} command could not be saved: {error}") from None
    view = goal_record_view(goal_id, goal)
    if record.run_id == runner.run_id:
        runner.set_goal(view)
        runner.publisher.goal_changed(GOAL_CHANGES[command], view)
    return view


def _goal_record(agent: Any, name: str) -> GoalRecord:
    return next(g for g in goal_records(agent.goals()) if g.name == name)
