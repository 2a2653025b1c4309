"""Publishing: what the runner's ticks and commands tell the event stream.

`Publisher.tick_written` is the runner's post-tick hook: after a tick is written it
publishes ``tick``, the robot's ``goal`` changes and, when the structure changed,
``network``. Commands publish ``goal`` and ``runner`` events through it, and a reset a
``snapshot`` to every client. Event names and payloads: `app.web.routes.events`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from app.web.broadcaster import Broadcaster
from app.web.convert import goal_view, select_keys, tick_event_data

if TYPE_CHECKING:
    from app.web.recorder import TickWritten
    from app.web.runner import Runner


class Publisher:
    """Turns ticks and commands into events on the broadcaster."""

    def __init__(self, runner: Runner, broadcaster: Broadcaster) -> None:
        self.runner = runner
        self.broadcaster = broadcaster

    def tick_written(self, written: TickWritten) -> None:
        """The post-tick hook: ``tick``, the robot's ``goal`` changes, ``network``."""
        result = written.result
        self.broadcaster.publish("tick", tick_event_data(result))
        for change in result.get("goal_changes", []):
            if change.get("origin") == "user":
                continue  # published when the command was applied
            row = self.runner.goal_row(str(change.get("goal")))
            if row is not None:
                self.broadcaster.publish(
                    "goal", {"change": change.get("change"), "goal": goal_view(row)}
                )
        if written.network is not None:
            self.broadcaster.publish("network", written.network)

    def goal_changed(self, change: str, goal: dict[str, Any]) -> None:
        self.broadcaster.publish("goal", {"change": change, "goal": goal})

    def runner_changed(self) -> None:
        self.broadcaster.publish(
            "runner",
            select_keys(self.runner.status(), ("running", "tick_rate", "scenario", "seed")),
        )

    def snapshot_to_all(self) -> None:
        """A ``snapshot`` to every client (after a reset); the caller holds the lock."""
        self.broadcaster.publish("snapshot", self.runner.snapshot_locked())
