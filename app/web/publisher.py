"""Publishing: what the runner's ticks and commands tell the event stream and the views.

`Publisher.tick_written` is the runner's post-tick hook: after a tick is written it
publishes ``tick``, the robot's ``goal`` changes and, when the structure changed,
``network``. Commands publish ``goal`` and ``runner`` events through it, and a reset a
``snapshot`` to every client. Event names and payloads: `app.web.routes.events`.

`views` gives the agent's views (network, world, behaviours, state) and the SSE
``snapshot`` frame as one immutable `Views` per version: the version moves with every
tick, goal, network, runner or snapshot event, so readers and connecting clients share
one copy until the next change. The first reader after a change takes the agent's views
under the runner's lock (the agent calls only); converting them to JSON data and
encoding the snapshot frame happen outside it, once, however many clients connect.
"""

from __future__ import annotations

import asyncio
import dataclasses
import functools
from typing import TYPE_CHECKING, Any

from app.web.broadcaster import Broadcaster, encode_event
from app.web.convert import jsonable, select_keys, tick_event_data

if TYPE_CHECKING:
    from app.web.recorder import TickWritten
    from app.web.runner import Runner


@dataclasses.dataclass(frozen=True)
class Views:
    """The agent's views and the runner's state at one version (never mutated)."""

    version: int
    event_id: int
    """The id of the newest event published when the views were taken."""
    runner: dict[str, Any]
    goals: list[dict[str, Any]]
    tick: dict[str, Any] | None
    network: Any
    world: Any
    behaviours: Any
    state: Any

    def snapshot_data(self) -> dict[str, Any]:
        """The ``snapshot`` event's payload."""
        return {
            "runner": self.runner,
            "goals": self.goals,
            "network": self.network,
            "world": self.world,
            "behaviours": self.behaviours,
            "tick": self.tick,
        }

    @functools.cached_property
    def snapshot_frame(self) -> bytes:
        """The ``snapshot`` event encoded once, with id `event_id`, for every client."""
        return encode_event("snapshot", self.event_id, self.snapshot_data())


class Publisher:
    """Turns ticks and commands into events, and keeps the shared views."""

    def __init__(self, runner: Runner, broadcaster: Broadcaster) -> None:
        self.runner = runner
        self.broadcaster = broadcaster
        self.version = 0
        """Moves with every event that changes what a snapshot shows."""
        self._views: Views | None = None
        self._building: asyncio.Future[Views] | None = None
        self._building_version = -1

    def _publish(self, name: str, data: dict[str, Any]) -> None:
        self.broadcaster.publish(name, data)
        self.version += 1

    def tick_written(self, written: TickWritten) -> None:
        """The post-tick hook: ``tick``, the robot's ``goal`` changes, ``network``."""
        result = written.result
        self._publish("tick", tick_event_data(result))
        for change in result.get("goal_changes", []):
            if change.get("origin") == "user":
                continue  # published when the command was applied
            goal = self.runner.goal(str(change.get("goal")))
            if goal is not None:
                self._publish("goal", {"change": change.get("change"), "goal": goal})
        if written.network is not None:
            self._publish("network", written.network)

    def goal_changed(self, change: str, goal: dict[str, Any]) -> None:
        self._publish("goal", {"change": change, "goal": goal})

    def runner_changed(self) -> None:
        self._publish(
            "runner",
            select_keys(self.runner.status(), ("running", "tick_rate", "scenario", "seed")),
        )

    async def snapshot_to_all(self) -> None:
        """A ``snapshot`` of the current run to every client (after a reset)."""
        self.version += 1
        views = await self.views()
        self._publish("snapshot", views.snapshot_data())

    # --- shared views -----------------------------------------------------------------

    async def views(self) -> Views:
        """The views of the current version, built once and shared (see the module doc)."""
        cached = self._views
        if cached is not None and cached.version == self.version:
            return cached
        building = self._building
        if building is None or self._building_version != self.version:
            # a build started before the last change may have taken the views before it
            building = self._building = asyncio.ensure_future(self._build())
            self._building_version = self.version
            building.add_done_callback(self._built)
        return await asyncio.shield(building)

    def _built(self, building: asyncio.Future[Views]) -> None:
        if self._building is building:
            self._building = None
        if not building.cancelled() and building.exception() is None:
            views = building.result()
            if self._views is None or views.version >= self._views.version:
                self._views = views

    async def _build(self) -> Views:
        runner = self.runner
        async with runner.lock:
            version, event_id = self.version, self.broadcaster.last_id
            status, goals, tick = runner.status(), runner.goals(), runner.last_tick
            raw = await asyncio.to_thread(runner.capture_views)
        data = await asyncio.to_thread(jsonable, raw)
        return Views(version, event_id, status, goals, tick, **data)
