"""Many SSE clients: one snapshot per version shared by all, built outside the runner's
lock; each event encoded once; the client count published a few times, not per client."""

from __future__ import annotations

import asyncio
from typing import Any

import anyio
import httpx
import pytest

from app.web import publisher as publisher_module
from app.web.broadcaster import Broadcaster
from app.web.routes.events import RETRY_FRAME, event_stream

pytestmark = pytest.mark.anyio


async def first_frame(client: httpx.AsyncClient, url: str, sse_reader: Any) -> Any:
    async with client.stream("GET", url) as response:
        return await sse_reader(response).next()


async def test_snapshot_when_20_clients_connect_at_once_then_built_once_and_shared(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    with anyio.fail_after(20):
        async with start_live_server(make_settings()) as live:
            runner = live.app.state.service.runner
            captures: list[int] = []
            capture = runner.capture_views

            def counted() -> Any:
                captures.append(runner.tick)
                return capture()

            runner.capture_views = counted
            limits = httpx.Limits(max_connections=50)
            async with httpx.AsyncClient(limits=limits) as client:
                assert (await client.post(live.url("step"), json={})).status_code == 200
                frames = await asyncio.gather(
                    *(first_frame(client, live.url("events"), sse_reader) for _ in range(20))
                )
                assert {f.event for f in frames} == {"snapshot"}
                assert all(f.data == frames[0].data and f.id == frames[0].id for f in frames)
                assert frames[0].data["runner"]["tick"] == 1
                assert captures == [1]
                # a reader of the views shares the same copy
                world = (await client.get(live.url("get_world"))).json()
                assert world == frames[0].data["world"] and captures == [1]
                assert (await client.post(live.url("step"), json={})).status_code == 200
                again = await first_frame(client, live.url("events"), sse_reader)
    assert again.data["runner"]["tick"] == 2
    assert captures == [1, 2]


async def test_views_when_built_then_converted_outside_the_runner_lock(
    start_service: Any, make_settings: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    async with start_service(make_settings()) as service:
        runner = service.app.state.service.runner
        locked: list[bool] = []
        convert = publisher_module.jsonable

        def watched(value: Any) -> Any:
            locked.append(runner.lock.locked())
            return convert(value)

        monkeypatch.setattr(publisher_module, "jsonable", watched)
        assert (await service.client.get(service.url("get_network"))).status_code == 200
    assert locked == [False]


async def test_events_when_published_then_every_client_gets_the_same_encoded_bytes() -> None:
    broadcaster = Broadcaster(first_id=1, clients_every=0)

    class Shared:
        event_id = 0
        snapshot_frame = b"event: snapshot\r\ndata: {}\r\n\r\n"

    async def snapshot() -> Any:
        return Shared

    streams = [event_stream(broadcaster, snapshot, None) for _ in range(3)]
    with anyio.fail_after(5):
        for stream in streams:
            assert await anext(stream) == RETRY_FRAME
            assert await anext(stream) is Shared.snapshot_frame
        event = broadcaster.publish("tick", {"tick": 1, "name": "Bake Cake"})
        received = []
        for stream in streams:
            frame = await anext(stream)
            while b"event: clients" in frame:
                frame = await anext(stream)
            received.append(frame)
        for stream in streams:
            await stream.aclose()
    assert all(frame is event.frame for frame in received)
    assert (
        event.frame
        == (
            f'id: {event.id}\r\nevent: tick\r\ndata: {{"tick":1,"name":"Bake Cake"}}\r\n\r\n'
        ).encode()
    )


async def test_clients_when_50_connect_together_then_count_published_twice() -> None:
    broadcaster = Broadcaster(first_id=1, clients_every=0.2)
    clients = [broadcaster.subscribe()[0] for _ in range(50)]
    assert broadcaster.last_id == 1  # the first connection at once, the rest held back
    await asyncio.sleep(0.3)
    assert broadcaster.last_id == 2
    counts = []
    while not clients[0].queue.empty():
        counts.append(clients[0].queue.get_nowait().data["count"])
    assert counts == [1, 50]
    assert clients[-1].queue.get_nowait().data == {"count": 50}
    broadcaster.close()
