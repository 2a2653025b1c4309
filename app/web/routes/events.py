"""The server-sent event stream, ``GET /api/events`` (sse-starlette, with keep-alive pings).

Every event has an integer ``id`` and JSON ``data``. The events, by ``event`` name:

``snapshot``
    ``{runner, goals, network, world, behaviours, tick}``: everything a page needs, sent
    first to a new client and to a client whose ``Last-Event-ID`` is older than the
    replay buffer (or unknown, e.g. from before a restart of the service); also sent to
    every client after a reset. ``runner`` is as in ``runner`` below plus ``tick`` and
    ``run_id``; ``goals`` a list of goals as in ``goal``; ``network`` as in ``network``;
    ``world`` as GET /api/world; ``behaviours`` as GET /api/behaviours; ``tick`` the
    last ``tick`` event's data, or null before the first tick of the run.
``tick``
    ``{tick, selected, energies: {behaviour: float}, position: [x, y], path: [[x, y], …],
    state: [proposition, …], learned: {goals: [name, …], behaviours: [name, …]},
    contributions: [{type, source, amount}, …]}`` after every tick;
    ``contributions`` are the largest energy contributions to the selected behaviour,
    as the agent reports them (why it has its energy).
``goal``
    ``{change, goal: {id, name, motivation, status, source, reason, version}}`` when a
    goal is ``discovered``, ``approved``, ``changed`` (its motivation), ``completed``,
    ``cancelled``, ``failed`` (no progress, `app.agent.progress`; ``reason`` says why) or
    ``restarted`` (by a person, or a failed goal retried by the robot); ``status`` is
    ``new``, ``active``, ``completed``, ``cancelled`` or ``failed``; ``source`` is the
    object whose tag taught the goal, or null; ``reason`` is null unless failed;
    ``version`` is +1 on every change (If-Match).
``network``
    ``{nodes, links}`` as GET /api/network, when the network's structure changed.
``clients``
    ``{count}``: the number of connected clients, whenever it changes.
``runner``
    ``{running, tick_rate, scenario, seed}`` after pause, resume, a tick-rate change or a
    reset.

A client reconnecting with ``Last-Event-ID`` gets the events it missed, in order, then
the live stream; the stream never replays an event twice. A client that falls
``history.client_queue`` events behind is dropped (its stream ends; browsers reconnect).

Text from tags (goal, behaviour and object names) is untrusted: it only ever travels
as JSON string data, and JSON escapes line breaks, so it cannot forge SSE fields; the
GUI must insert it as text, never as HTML.
"""

from __future__ import annotations

import asyncio
import json
import logging
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Header
from sse_starlette import EventSourceResponse, ServerSentEvent

from app.web.broadcaster import Event
from app.web.deps import ServiceDep, ServiceState

logger = logging.getLogger(__name__)

router = APIRouter(prefix="/api", tags=["events"])

RETRY_MS = 2_000
"""Reconnection delay the browser is told to use."""


def encode(
    name: str, event_id: int, data: dict[str, Any], retry: int | None = None
) -> ServerSentEvent:
    """One SSE frame with JSON data."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return ServerSentEvent(data=text, event=name, id=str(event_id), retry=retry)


def parse_last_event_id(value: str | None) -> int | None:
    """The integer of a Last-Event-ID header, or None when absent or not ours."""
    if value is None:
        return None
    try:
        return int(value.strip())
    except ValueError:
        return None


async def event_stream(
    service: ServiceState, last_event_id: int | None
) -> AsyncIterator[ServerSentEvent]:
    """Snapshot or missed events first, then live events until dropped or closed."""
    runner, broadcaster = service.runner, service.broadcaster
    async with runner.lock:
        first: list[ServerSentEvent] = []
        if broadcaster.backlog(last_event_id) is None:
            first.append(encode("snapshot", broadcaster.last_id, runner.snapshot_locked()))
        client, backlog = broadcaster.subscribe(last_event_id)
    first.extend(encode(e.name, e.id, e.data) for e in backlog or [])
    try:
        for index, frame in enumerate(first):
            if index == 0:
                frame.retry = RETRY_MS
            yield frame
        while True:
            event: Event | None = await client.next_event()
            if event is None:
                break
            yield encode(event.name, event.id, event.data)
    except asyncio.CancelledError:
        logger.debug("SSE client disconnected")
        raise
    finally:
        broadcaster.unsubscribe(client)


@router.get(
    "/events",
    response_class=EventSourceResponse,
    responses={200: {"content": {"text/event-stream": {}}, "description": "event stream"}},
)
async def events(
    service: ServiceDep,
    last_event_id: Annotated[str | None, Header(description="id of the last event seen")] = None,
) -> EventSourceResponse:
    """The live event stream; see the module documentation for the events."""
    settings = service.settings
    return EventSourceResponse(
        event_stream(service, parse_last_event_id(last_event_id)),
        ping=settings.sse_ping,
        send_timeout=settings.sse_send_timeout,
    )
