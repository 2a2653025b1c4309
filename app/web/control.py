"""A person's control of the run on the service: breakpoints, force and forbid
(`app.agent.control`, `app.agent.breakpoints`).

The commands (`add_breakpoint`, `remove_breakpoint`, `force`, `forbid`, `release`) change
the agent under the runner's lock and are journalled in ``commands`` as goal commands are
(``command`` one of `CONTROL_COMMANDS`; ``goal`` holds the behaviour's name, the
breakpoint's JSON or its id; ``motivation`` the tick count), then acknowledged once
written: the agent's snapshot holds its control, and a restart replays the journal after
it (`apply_control_command`), so breakpoints, forces and bans survive a restart.

After each written tick `Controller.tick_written` publishes a ``breakpoint`` event for
every breakpoint the tick fired (the runner paused under its lock as soon as the tick
returned, `Runner._advance`), then ``runner``, and a ``control`` event whenever what is
forced or forbidden changed (every tick while something is, as the ticks count down).
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any, Protocol, cast

from app.store import repository

if TYPE_CHECKING:
    from app.web.recorder import TickWritten
    from app.web.runner import Runner

CONTROL_COMMANDS = frozenset({"force", "forbid", "release", "breakpoint", "unbreakpoint"})
"""Journal command names of the control commands (the goal commands are the others)."""


class ControlledAgent(Protocol):
    """What an agent offers for control (`app.agent.agent.Agent`)."""

    def force(self, behaviour: str, ticks: int) -> dict[str, Any]: ...
    def forbid(self, behaviour: str, ticks: int) -> dict[str, Any]: ...
    def release(self, behaviour: str) -> dict[str, Any]: ...
    def add_breakpoint(self, spec: dict[str, Any]) -> dict[str, Any]: ...
    def remove_breakpoint(self, breakpoint_id: int) -> dict[str, Any]: ...
    def control_view(self) -> dict[str, Any]: ...


class NoControlError(RuntimeError):
    """The run's agent offers no control (an agent without `control_view`)."""


class ControlNotSavedError(RuntimeError):
    """The command was applied but could not be written to the store."""


def controlled(agent: Any) -> ControlledAgent:
    if not hasattr(agent, "control_view"):
        raise NoControlError("this run's agent cannot be forced, forbidden or given breakpoints")
    return cast(ControlledAgent, agent)


def apply_control_command(agent: Any, command: str, subject: str, number: float | None) -> Any:
    """Apply one journalled control command (KeyError: unknown behaviour or breakpoint;
    ValueError, pydantic's ValidationError among them: refused)."""
    target = controlled(agent)
    if command == "force":
        return target.force(subject, int(number or 0))
    if command == "forbid":
        return target.forbid(subject, int(number or 0))
    if command == "release":
        return target.release(subject)
    if command == "breakpoint":
        return target.add_breakpoint(json.loads(subject))
    if command == "unbreakpoint":
        return target.remove_breakpoint(int(subject))
    raise ValueError(f"unknown control command {command!r}")


class Controller:
    """The runner's side of control: the commands, the last hit, the events."""

    def __init__(self, runner: Runner) -> None:
        self.runner = runner
        self.last_hit: dict[str, Any] | None = None
        """The newest breakpoint hit of the current run (with its ``run_id``)."""
        self._left: Any = None

    async def command(self, command: str, subject: str, number: float | None = None) -> Any:
        """Apply a control command under the lock, journal it, and answer once written."""
        runner = self.runner
        async with runner.lock:
            agent = controlled(runner.agent)
            answer = apply_control_command(agent, command, subject, number)
            run_id, tick = runner.run_id, runner.agent_tick
            view = agent.control_view()
            written = runner.recorder.write(
                lambda session: repository.add_command(
                    session,
                    run_id=run_id,
                    tick=tick,
                    command=command,
                    goal=subject,
                    motivation=number,
                )
            )
        try:
            await written
        except Exception as error:
            runner.snapshot_due = True  # the agent has it: the next snapshot keeps it
            runner.record_error(f"writing a control command: {type(error).__name__}: {error}")
            raise ControlNotSavedError(
                f"the {command} command could not be saved: {error}"
            ) from None
        if run_id == runner.run_id:
            self._publish_control(view)
        return answer

    async def view(self) -> dict[str, Any]:
        """Forced and forbidden behaviours, the breakpoints, the last hit of this run."""
        runner = self.runner
        async with runner.lock:
            view = controlled(runner.agent).control_view()
        hit = self.last_hit
        return {**view, "last_hit": hit if hit and hit["run_id"] == runner.run_id else None}

    def _publish_control(self, view: dict[str, Any]) -> None:
        data = {"forced": view["forced"], "forbidden": view["forbidden"]}
        if "breakpoints" in view:
            data["breakpoints"] = view["breakpoints"]
        self._left = {"forced": view["forced"], "forbidden": view["forbidden"]}
        self.runner.broadcaster.publish("control", data)

    def tick_written(self, written: TickWritten) -> None:
        """The post-tick hook: ``breakpoint`` events (then ``runner``) and ``control``."""
        result = written.result
        runner = self.runner
        control = result.get("control") or {}
        left = control.get("left")
        if left is not None and left != self._left:
            self._publish_control(left)
        hits = result.get("breakpoints") or []
        for hit in hits:
            data = {**hit, "running": runner.running}
            self.last_hit = {**data, "run_id": runner.run_id}
            runner.broadcaster.publish("breakpoint", data)
        if hits:
            runner.publisher.runner_changed()
