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
    contributions: [{type, source, amount}, …], faults: [{type, behaviour | object}, …]}``
    after every tick; ``contributions`` are the largest energy contributions to the
    selected behaviour, as the agent reports them (why it has its energy); ``faults`` the
    faults injected in that tick (scenario key ``faults``). When ``selected`` is a
    high-level behaviour (`app.agent.hierarchy`) the event also has ``subnetworks``
    (``[{behaviour, path, goals, selected, energies, executable, committed, blocked,
    threshold, iterations}, …]``, top down: each sub-network's decision), ``executed``
    (the low-level behaviour whose action ran) and ``succeeded`` (high-level behaviours
    that succeeded, paths joined by " / ").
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
    reset (and after a breakpoint paused the run).
``breakpoint``
    ``{id, kind, tick, reason, running}`` for each breakpoint a tick fired
    (`app.agent.breakpoints`), after that tick's ``tick`` event; the runner paused before
    the next tick (``running`` false), e.g. ``reason`` "energy of Bake crossed 20.0
    upward: 18.2 → 21.4".
``control``
    ``{forced: [{behaviour, ticks}], forbidden: [{behaviour, ticks}], breakpoints?}``
    (ticks left) after a force, forbid, release or breakpoint command, and after every
    tick that changed the ticks left (`app.web.control`).

Query parameters (a bad value is a 422 problem with a short ``detail``):

``ticks=all`` (the default)
    every ``tick`` event, as above (the Charts page, which draws every tick's energies).
``ticks=latest`` and optionally ``every_ms`` (10 to 10 000, default 100)
    at most one ``tick`` event per ``every_ms``, the newest (`app.web.coalescing`): a tick
    that comes sooner than ``every_ms`` after the last one sent is held and sent when its
    interval has passed, replaced by a newer one meanwhile; every other event is sent at
    once, right after the held tick, so the order (and the growing ids) of the full stream
    are kept. A sent tick carries the ``faults`` of the ticks it replaced (in order), and
    its ``learned`` and ``succeeded`` are the union over them; the other fields are its
    own. Replay and snapshots are as for ``ticks=all``, and a replayed backlog is coalesced
    too. ``every_ms`` without ``ticks=latest`` is a 422. The GUI's pages that show only
    the newest state use it (``static/js/live.js``; ``<body data-ticks="all">`` opts out).

A client reconnecting with ``Last-Event-ID`` gets the events it missed, in order, then
the live stream; the stream never replays an event twice. A client that falls
``history.client_queue`` events behind is dropped (its stream ends; browsers reconnect).

Text from tags (goal, behaviour and object names) is untrusted: it only ever travels
as JSON string data, and JSON escapes line breaks, so it cannot forge SSE fields; the
GUI must insert it as text, never as HTML.

Under load: every event is encoded once by the broadcaster and each client is sent the
same bytes; the snapshot is one shared frame per version of the run (`Publisher.views`),
built outside the runner's lock however many clients connect at once; and a send has no
timeout scope of its own unless ``sse_send_timeout`` is set (a client that falls behind is
dropped by its bounded queue instead).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Annotated, Literal, Protocol

from fastapi import APIRouter, Header, HTTPException, Query, status
from sse_starlette import EventSourceResponse
from starlette.types import Message, Send

from app.web.broadcaster import Broadcaster, Event, Subscription
from app.web.coalescing import TickCoalescer
from app.web.deps import ServiceDep

logger = logging.getLogger(__name__)

router = APIRouter(prefix="/api", tags=["events"])

RETRY_MS = 2_000
"""Reconnection delay the browser is told to use."""

DEFAULT_EVERY_MS = 100
"""The interval of ``ticks=latest`` when ``every_ms`` is not given."""
MIN_EVERY_MS, MAX_EVERY_MS = 10, 10_000
"""The bounds of ``every_ms``."""

RETRY_FRAME = f"retry: {RETRY_MS}\r\n\r\n".encode()
"""Sent first on every stream (a frame with no data dispatches no event)."""


class SnapshotLike(Protocol):
    """A shared snapshot: the newest event id it includes and its encoded frame."""

    @property
    def event_id(self) -> int: ...
    @property
    def snapshot_frame(self) -> bytes: ...


def parse_last_event_id(value: str | None) -> int | None:
    """The integer of a Last-Event-ID header, or None when absent or not ours."""
    if value is None:
        return None
    try:
        return int(value.strip())
    except ValueError:
        return None


async def event_stream(
    broadcaster: Broadcaster,
    snapshot: Callable[[], Awaitable[SnapshotLike]],
    last_event_id: int | None,
    coalescer: TickCoalescer | None = None,
) -> AsyncIterator[bytes]:
    """Snapshot or missed events first, then live events until dropped or closed.

    A client that needs a snapshot gets the shared one and then every event published
    after it (so nothing falls between the snapshot and the live stream). With a
    `coalescer` (``ticks=latest``), the backlog and the live events pass through it: a
    held tick goes out when it is due or just before the next other event.
    """
    first = [RETRY_FRAME]
    since = last_event_id
    if broadcaster.backlog(last_event_id) is None:
        shared = await snapshot()
        first.append(shared.snapshot_frame)
        since = shared.event_id
    client, backlog = broadcaster.subscribe(since)
    if coalescer is None:
        first.extend(event.frame for event in backlog or [])
    else:
        for event in backlog or []:
            first.extend(coalescer.feed(event, hold=True))
        first.extend(coalescer.flush())
    try:
        for frame in first:
            yield frame
        if coalescer is not None:
            async for frame in _coalesced(client, coalescer):
                yield frame
            return
        while True:
            live: Event | None = await client.next_event()
            if live is None:
                break
            yield live.frame
    except asyncio.CancelledError:
        logger.debug("SSE client disconnected")
        raise
    finally:
        broadcaster.unsubscribe(client)


async def _coalesced(client: Subscription, coalescer: TickCoalescer) -> AsyncIterator[bytes]:
    """The frames of `client`'s live events through `coalescer`: a held tick is sent
    when it is due, or before the next event, whichever comes first."""
    while True:
        wait = coalescer.until_due()
        try:
            async with asyncio.timeout(wait):
                event = await client.next_event()
        except TimeoutError:
            for frame in coalescer.flush():
                yield frame
            continue
        if event is None:
            return
        for frame in coalescer.feed(event):
            yield frame


class SharedEventResponse(EventSourceResponse):
    """sse-starlette's response; without ``send_timeout`` a send is awaited as it is,
    with no cancel scope around it (one scope per send per client costs 12 to 34 µs,
    the whole budget of an event shared by a hundred clients)."""

    async def _send_with_timeout(self, send: Send, message: Message) -> None:
        if self.send_timeout is not None:
            await super()._send_with_timeout(send, message)
            return
        try:
            await send(message)
        except BaseException:
            self._send_interrupted = True
            raise


@router.get(
    "/events",
    response_class=EventSourceResponse,
    responses={200: {"content": {"text/event-stream": {}}, "description": "event stream"}},
)
async def events(
    service: ServiceDep,
    last_event_id: Annotated[str | None, Header(description="id of the last event seen")] = None,
    ticks: Annotated[
        Literal["all", "latest"],
        Query(description="`all`: every tick event; `latest`: at most one per every_ms"),
    ] = "all",
    every_ms: Annotated[
        int | None,
        Query(
            ge=MIN_EVERY_MS,
            le=MAX_EVERY_MS,
            description=f"with ticks=latest: the interval (default {DEFAULT_EVERY_MS} ms)",
        ),
    ] = None,
) -> EventSourceResponse:
    """The live event stream; see the module documentation for the events and the
    coalesced form (``ticks=latest``)."""
    if every_ms is not None and ticks != "latest":
        raise HTTPException(
            status.HTTP_422_UNPROCESSABLE_CONTENT, "every_ms applies to ticks=latest only"
        )
    coalescer = None
    if ticks == "latest":
        coalescer = TickCoalescer((every_ms or DEFAULT_EVERY_MS) / 1000)
    settings = service.settings
    return SharedEventResponse(
        event_stream(
            service.broadcaster,
            service.runner.publisher.views,
            parse_last_event_id(last_event_id),
            coalescer,
        ),
        ping=settings.sse_ping,
        send_timeout=settings.sse_send_timeout,
    )
