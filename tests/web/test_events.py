"""The SSE stream read from a live uvicorn server on 127.0.0.1, bounded in time."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import anyio
import httpx
import pytest

pytestmark = pytest.mark.anyio

TICK_KEYS = {
    "tick",
    "selected",
    "energies",
    "position",
    "path",
    "state",
    "learned",
    "contributions",
    "faults",
    "avoided",
}


@asynccontextmanager
async def stream(
    client: httpx.AsyncClient, live: Any, sse_reader: Any, last_event_id: int | None = None
) -> AsyncIterator[Any]:
    headers = {} if last_event_id is None else {"Last-Event-ID": str(last_event_id)}
    async with client.stream("GET", live.url("events"), headers=headers) as response:
        assert response.status_code == 200
        assert response.headers["content-type"].startswith("text/event-stream")
        yield sse_reader(response)


@asynccontextmanager
async def serving(
    start_live_server: Any, settings: Any
) -> AsyncIterator[tuple[Any, httpx.AsyncClient]]:
    """A live server on `settings` and a client of it, all of it within 10 s."""
    with anyio.fail_after(10):
        async with start_live_server(settings) as live, httpx.AsyncClient() as client:
            yield live, client


async def step(client: httpx.AsyncClient, live: Any, times: int = 1) -> None:
    for _ in range(times):
        assert (await client.post(live.url("step"), json={})).status_code == 200


async def test_events_when_client_connects_then_snapshot_first_then_client_count(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with stream(client, live, sse_reader) as events:
            snapshot = await events.next()
            assert snapshot.event == "snapshot"
            assert isinstance(snapshot.id, int)
            assert set(snapshot.data) >= {"runner", "goals", "network", "world"}
            assert snapshot.data["goals"][0]["name"] == "Explore"
            assert snapshot.data["runner"]["running"] is False
            clients = await events.next()
            assert (clients.event, clients.data, clients.id) == (
                "clients",
                {"count": 1},
                snapshot.id + 1,
            )


async def test_events_when_ticks_then_tick_goal_and_network_events_in_order(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with stream(client, live, sse_reader) as events:
            await events.until(lambda f: f.event == "clients")
            await step(client, live, 3)
            frames = await events.collect(lambda f: f.event == "network" and f.data["links"])
    names = [(f.event, f.data.get("tick")) for f in frames]
    assert names == [
        ("tick", 1),
        ("network", None),
        ("tick", 2),
        ("tick", 3),
        ("goal", None),
        ("network", None),
    ]
    ids = [f.id for f in frames]
    assert ids == sorted(ids) and len(set(ids)) == len(ids)
    tick = frames[3].data
    assert set(tick) == TICK_KEYS
    assert tick["position"] == [3, 0]
    assert tick["learned"] == {"goals": ["Bake Cake"], "behaviours": ["Bake"]}
    goal = frames[4].data
    assert goal["change"] == "discovered"
    assert set(goal["goal"]) == {
        "id",
        "name",
        "motivation",
        "status",
        "source",
        "reason",
        "version",
    }
    assert (goal["goal"]["name"], goal["goal"]["source"]) == ("Bake Cake", "Kitchen")


async def test_events_when_reconnecting_with_last_event_id_then_missed_events_only(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with stream(client, live, sse_reader) as events:
            await step(client, live, 1)
            seen = await events.until(lambda f: f.event == "tick")
        await step(client, live, 2)
        async with stream(client, live, sse_reader, last_event_id=seen.id) as events:
            frames = await events.collect(lambda f: f.event == "tick" and f.data["tick"] == 3)
    assert frames[0].event != "snapshot"
    assert frames[0].id == seen.id + 1
    assert [f.data["tick"] for f in frames if f.event == "tick"] == [2, 3]


async def test_events_when_last_event_id_too_old_then_snapshot(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    settings = make_settings(history={"replay_events": 3})
    async with serving(start_live_server, settings) as (live, client):
        await step(client, live, 6)
        async with stream(client, live, sse_reader, last_event_id=1) as events:
            first = await events.next()
            assert first.event == "snapshot"
            assert first.data["runner"]["tick"] == 6
            assert first.data["tick"]["tick"] == 6


async def test_events_when_last_event_id_unknown_then_snapshot(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with stream(client, live, sse_reader, last_event_id=10_000) as events:
            assert (await events.next()).event == "snapshot"


async def test_events_when_two_clients_then_both_counted_and_both_see_goal_change(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        await step(client, live, 3)
        async with (
            stream(client, live, sse_reader) as first,
            stream(client, live, sse_reader) as second,
        ):
            counted = await first.until(lambda f: f.event == "clients" and f.data["count"] == 2)
            assert counted.data == {"count": 2}
            goals = (await client.get(live.url("list_goals"))).json()
            cake = next(g for g in goals if g["name"] == "Bake Cake")
            await client.patch(
                live.url("update_goal", goal_id=cake["id"]), json={"motivation": 0.2}
            )
            for events in (first, second):
                frame = await events.until(lambda f: f.event == "goal")
                assert frame.data["change"] == "changed"
                assert frame.data["goal"] == {
                    **cake,
                    "motivation": 0.2,
                    "version": cake["version"] + 1,
                }


async def test_events_when_goal_changed_by_a_person_then_one_goal_event_only(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        await step(client, live, 1)
        async with stream(client, live, sse_reader) as events:
            await events.until(lambda f: f.event == "clients")
            explore = (await client.get(live.url("list_goals"))).json()[0]
            await client.post(live.url("cancel_goal", goal_id=explore["id"]), json={})
            await step(client, live, 2)
            frames = await events.collect(lambda f: f.data.get("tick") == 3)
        history = (await client.get(live.url("get_history"))).json()
    assert [(f.event, f.data.get("change")) for f in frames] == [
        ("goal", "cancelled"),
        ("tick", None),
        ("tick", None),
    ]
    # the tick after the command still records it, for the charts' marks
    assert history[1]["goal_changes"] == [
        {"goal": "Explore", "change": "cancelled", "origin": "user"}
    ]


async def test_events_when_a_client_leaves_then_others_get_new_count(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with stream(client, live, sse_reader) as first:
            await first.until(lambda f: f.event == "clients")
            async with stream(client, live, sse_reader) as second:
                await second.until(lambda f: f.event == "clients")
                await first.until(lambda f: f.event == "clients" and f.data["count"] == 2)
            frame = await first.until(lambda f: f.event == "clients")
            assert frame.data == {"count": 1}


async def test_events_when_runner_controlled_then_runner_events(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with stream(client, live, sse_reader) as events:
            await events.until(lambda f: f.event == "clients")
            await client.patch(live.url("update_runner"), json={"tick_rate": 2})
            frame = await events.until(lambda f: f.event == "runner")
            assert frame.data == {
                "running": False,
                "tick_rate": 2.0,
                "scenario": frame.data["scenario"],
                "seed": 0,
            }
            await client.post(live.url("resume"), json={})
            frame = await events.until(lambda f: f.event == "runner")
            assert frame.data["running"] is True
            await client.post(live.url("pause"), json={})


async def test_events_when_reset_then_runner_and_snapshot_of_new_run(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        await step(client, live, 4)
        scenario = (await client.get(live.url("get_runner"))).json()["scenario"]
        async with stream(client, live, sse_reader) as events:
            await events.until(lambda f: f.event == "clients")
            await client.post(live.url("reset"), json={"scenario": scenario, "seed": 3})
            runner = await events.until(lambda f: f.event == "runner")
            snapshot = await events.next()
    assert runner.data["seed"] == 3
    assert snapshot.event == "snapshot"
    assert snapshot.data["runner"]["tick"] == 0
    assert [g["name"] for g in snapshot.data["goals"]] == ["Explore"]


async def test_events_when_idle_then_keepalive_pings(
    start_live_server: Any, make_settings: Any
) -> None:
    async with serving(start_live_server, make_settings(sse_ping=0.1)) as (live, client):
        async with client.stream("GET", live.url("events")) as response:
            async for line in response.aiter_lines():
                if line.startswith(": ping"):
                    break


async def test_events_when_service_stops_with_open_stream_then_stream_ends(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    with anyio.fail_after(15):
        async with httpx.AsyncClient() as client:
            async with start_live_server(make_settings()) as live:
                response_cm = client.stream("GET", live.url("events"))
                response = await response_cm.__aenter__()
                events = sse_reader(response)
                await events.until(lambda f: f.event == "clients")
            # the server is down: the stream has ended rather than hanging
            with pytest.raises((StopAsyncIteration, httpx.RemoteProtocolError, httpx.ReadError)):
                while True:
                    await events.next()
            await response_cm.__aexit__(None, None, None)


async def test_events_when_reconnecting_after_service_restart_then_snapshot_of_continued_run(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    settings = make_settings()
    with anyio.fail_after(15):
        async with httpx.AsyncClient() as client:
            async with start_live_server(settings) as live:
                async with stream(client, live, sse_reader) as events:
                    await step(client, live, 2)
                    seen = await events.until(lambda f: f.event == "tick" and f.data["tick"] == 2)
            async with start_live_server(settings) as live:
                # more events than the first service published before `seen`
                await step(client, live, 6)
                async with stream(client, live, sse_reader, last_event_id=seen.id) as events:
                    first = await events.next()
    assert first.event == "snapshot"
    assert first.id is not None and seen.id is not None and first.id > seen.id
    assert first.data["runner"]["tick"] == 8


async def test_event_stream_when_client_falls_behind_then_dropped_and_stream_ends() -> None:
    from types import SimpleNamespace

    from app.web.broadcaster import Broadcaster, encode_event
    from app.web.routes.events import RETRY_FRAME, event_stream

    broadcaster = Broadcaster(queue_size=2, first_id=1)
    shared = SimpleNamespace(event_id=0, snapshot_frame=encode_event("snapshot", 0, {}))

    async def snapshot() -> Any:
        return shared

    frames = event_stream(broadcaster, snapshot, None)
    with anyio.fail_after(5):
        assert await anext(frames) == RETRY_FRAME
        assert await anext(frames) is shared.snapshot_frame
        assert broadcaster.client_count == 1
        for tick in range(5):  # the client reads nothing meanwhile
            broadcaster.publish("tick", {"tick": tick})
        assert broadcaster.client_count == 0
        with pytest.raises(StopAsyncIteration):
            await anext(frames)
