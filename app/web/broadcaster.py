"""Fan-out of server-sent events to every connected client, never waiting for one.

Each event gets the next integer id. Ids start from the microseconds since the epoch
when the broadcaster was made (an integer a browser holds exactly), so the ids of a
restarted service are all above those of the one before: an id from before a restart is
never mistaken for a recent one, and its client gets a snapshot.

Each client has a bounded `asyncio.Queue` filled with `put_nowait`; a client whose
queue is full is dropped (its stream ends and the browser reconnects with
``Last-Event-ID``), so the tick loop never blocks on a slow client. The last events are
kept in a replay buffer: a client reconnecting with ``Last-Event-ID`` gets what it
missed, or ``None`` as backlog when the id is older than the buffer (or unknown, e.g.
from before a restart), in which case the SSE route sends it a full snapshot first.
Connecting and leaving publish the client count as a ``clients`` event (figure 5-9's
"Connected Client"): at once when the count has been still for `clients_every` seconds,
else once at the end of that interval with the count then, so 200 clients connecting
together cost a few events sent to each of them, not 200.

Each event is encoded once, when it is published (`Event.frame`, the SSE bytes): every
client, and every replay, sends that same object.

Event names and payloads are documented in `app.web.routes.events`.
"""

from __future__ import annotations

import asyncio
import json
import logging
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import orjson
from sse_starlette import ServerSentEvent

logger = logging.getLogger(__name__)


def encode_event(name: str, event_id: int, data: dict[str, Any]) -> bytes:
    """One SSE frame (``id``, ``event``, JSON ``data``) as the bytes sent on the wire.

    Compact UTF-8 JSON by orjson (ten times faster than `json.dumps` on a tick event,
    which is encoded every tick; non-finite floats, which `jsonable` already turned into
    None, would be null), `json.dumps` for what orjson refuses (integers beyond 64 bits,
    keys that are not strings)."""
    try:
        text = orjson.dumps(data).decode()
    except TypeError:
        text = json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return ServerSentEvent(data=text, event=name, id=str(event_id)).encode()


@dataclass(frozen=True)
class Event:
    """One server-sent event: id, name (`event:` field), JSON-able data, and `frame`,
    the event encoded once for every client."""

    id: int
    name: str
    data: dict[str, Any]
    frame: bytes = field(repr=False)


@dataclass(eq=False)
class Subscription:
    """One connected client's queue; `dropped` is set when it fell too far behind."""

    queue: asyncio.Queue[Event | None]
    dropped: bool = False
    closed: bool = field(default=False)

    async def next_event(self) -> Event | None:
        """The next event, or None once the subscription was dropped or closed."""
        if self.dropped or self.closed:
            return None
        event = await self.queue.get()
        if self.dropped or self.closed:
            return None
        return event


class Broadcaster:
    """Numbered events, a replay buffer and bounded per-client queues."""

    def __init__(
        self,
        *,
        replay: int = 2_000,
        queue_size: int = 256,
        first_id: int | None = None,
        clients_every: float = 0.25,
    ) -> None:
        self._replay: deque[Event] = deque(maxlen=replay)
        self._clients_every = clients_every
        self._clients_at = -float("inf")
        self._clients_timer: asyncio.TimerHandle | None = None
        self._queue_size = queue_size
        self._clients: set[Subscription] = set()
        if first_id is None:
            first_id = time.time_ns() // 1_000
        self._last_id = first_id - 1
        self.dropped_count = 0
        """How many clients were dropped for being too slow."""

    @property
    def last_id(self) -> int:
        """The id of the newest event published (``first_id - 1`` before the first)."""
        return self._last_id

    @property
    def client_count(self) -> int:
        """The number of clients connected now."""
        return len(self._clients)

    def publish(self, name: str, data: dict[str, Any]) -> Event:
        """Number `data` as the next event, keep it for replay and queue it to every client.

        Never blocks: a client whose queue is full is dropped and the new client count
        published.
        """
        event = self._publish(name, data)
        if self._drop_full(event):
            self._clients_changed()
        return event

    def _publish(self, name: str, data: dict[str, Any]) -> Event:
        self._last_id += 1
        event = Event(self._last_id, name, data, encode_event(name, self._last_id, data))
        self._replay.append(event)
        return event

    def _drop_full(self, event: Event) -> bool:
        """Queue `event` to every client; drop those whose queue is full."""
        slow = []
        for client in self._clients:
            try:
                client.queue.put_nowait(event)
            except asyncio.QueueFull:
                slow.append(client)
        for client in slow:
            client.dropped = True
            self._clients.discard(client)
            self.dropped_count += 1
            logger.warning("dropped a slow SSE client (queue of %d full)", self._queue_size)
        return bool(slow)

    def _clients_changed(self) -> None:
        """Publish the count now, or at the end of the `clients_every` interval."""
        if self._clients_timer is not None:
            return  # the count is published when the timer fires
        wait = self._clients_at + self._clients_every - time.monotonic()
        if wait <= 0:
            self._publish_clients()
        else:
            loop = asyncio.get_running_loop()
            self._clients_timer = loop.call_later(wait, self._publish_clients)

    def _publish_clients(self) -> None:
        self._clients_timer = None
        self._clients_at = time.monotonic()
        while self._drop_full(self._publish("clients", {"count": len(self._clients)})):
            pass

    def backlog(self, last_event_id: int | None) -> list[Event] | None:
        """The events after `last_event_id`, or None when they are no longer all kept.

        None too for no id at all or an id this broadcaster never gave out.
        """
        if last_event_id is None or last_event_id > self._last_id or last_event_id < 0:
            return None
        oldest = self._replay[0].id if self._replay else self._last_id + 1
        if last_event_id < oldest - 1:
            return None
        return [event for event in self._replay if event.id > last_event_id]

    def subscribe(
        self, last_event_id: int | None = None
    ) -> tuple[Subscription, list[Event] | None]:
        """Connect a client; returns its subscription and backlog (None: needs a snapshot).

        The client's own queue receives the `clients` event announcing it.
        """
        backlog = self.backlog(last_event_id)
        client = Subscription(asyncio.Queue(maxsize=self._queue_size))
        self._clients.add(client)
        self._clients_changed()
        return client, backlog

    def unsubscribe(self, client: Subscription) -> None:
        """Disconnect a client (idempotent) and publish the new count."""
        client.closed = True
        if client in self._clients:
            self._clients.discard(client)
            self._clients_changed()

    def close(self) -> None:
        """End every client's stream (service shutdown)."""
        if self._clients_timer is not None:
            self._clients_timer.cancel()
            self._clients_timer = None
        for client in list(self._clients):
            client.closed = True
            try:
                client.queue.put_nowait(None)
            except asyncio.QueueFull:
                pass
        self._clients.clear()
