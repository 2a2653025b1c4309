"""``GET /api/events?ticks=latest``: the coalesced stream read from a live uvicorn server
next to the full one (runs paused and stepped through the API, so what each stream holds
does not depend on the machine's speed; a held tick waits 10 s unless another event
sends it first)."""

from __future__ import annotations

import time
from contextlib import AsyncExitStack
from pathlib import Path
from typing import Any

import anyio
import httpx
import pytest

from app.scenarios.loader import load_scenario
from tests.web.test_events import serving, step

pytestmark = pytest.mark.anyio

HOLD = "ticks=latest&every_ms=10000"


def shape(frames: list[Any]) -> list[tuple[str, Any]]:
    return [(f.event, f.data.get("tick") if f.event == "tick" else None) for f in frames]


async def open_stream(
    stack: Any, client: httpx.AsyncClient, url: str, sse_reader: Any, **headers: str
) -> Any:
    response = await stack.enter_async_context(client.stream("GET", url, headers=headers))
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/event-stream")
    return sse_reader(response)


def folded(full: list[Any]) -> list[list[Any]]:
    """The full stream's ticks grouped as the coalesced stream must send them: the first
    tick alone (nothing was sent before it), then each run of ticks up to the next
    other event."""
    groups: list[list[Any]] = []
    run: list[Any] = []
    for frame in full:
        if frame.event == "tick":
            if not groups and not run:
                groups.append([frame])
            else:
                run.append(frame)
        elif run:
            groups.append(run)
            run = []
    return groups


async def test_coalesced_when_stepped_then_newest_tick_before_each_other_event_in_order(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        async with AsyncExitStack() as stack:
            full = await open_stream(stack, client, live.url("events"), sse_reader)
            latest = await open_stream(stack, client, live.url("events") + "?" + HOLD, sse_reader)
            for events in (full, latest):
                assert (await events.next()).event == "snapshot"
                await events.until(lambda f: f.event == "clients" and f.data["count"] == 2)
            await step(client, live, 8)
            await client.patch(live.url("update_runner"), json={"tick_rate": 7})
            everything = await full.collect(lambda f: f.event == "runner")
            coalesced = await latest.collect(lambda f: f.event == "runner")
    assert shape(everything) == [
        ("tick", 1),
        ("network", None),
        ("tick", 2),
        ("tick", 3),
        ("goal", None),
        ("network", None),
        ("tick", 4),
        ("tick", 5),
        ("tick", 6),
        ("goal", None),
        ("network", None),
        ("tick", 7),
        ("tick", 8),
        ("runner", None),
    ]
    # Ticks 2-3, 4-6 and 7-8 each arrive as their newest, just before the event after them.
    assert shape(coalesced) == [
        ("tick", 1),
        ("network", None),
        ("tick", 3),
        ("goal", None),
        ("network", None),
        ("tick", 6),
        ("goal", None),
        ("network", None),
        ("tick", 8),
        ("runner", None),
    ]
    by_id = {f.id: f for f in everything}
    assert [f.id for f in coalesced] == sorted(by_id[f.id].id for f in coalesced)
    for frame in coalesced:
        assert frame.data == by_id[frame.id].data  # the same event (nothing to merge here)
    assert coalesced[2].data["learned"] == {"goals": ["Bake Cake"], "behaviours": ["Bake"]}


async def test_coalesced_when_skipped_ticks_had_faults_then_newest_carries_them_all(
    start_live_server: Any, make_settings: Any, sse_reader: Any, tmp_path: Path
) -> None:
    # The real agent on dbn-cake with every action failing: a fault in every tick.
    scenario = tmp_path / "cake-faults.json"
    spec = load_scenario("dbn-cake", ["faults.action_failure=1"])
    scenario.write_text(spec.model_dump_json(exclude_none=True), encoding="utf-8")
    settings = make_settings(scenario=str(scenario))
    with anyio.fail_after(30):
        async with start_live_server(settings, real=True) as live, httpx.AsyncClient() as client:
            async with AsyncExitStack() as stack:
                full = await open_stream(stack, client, live.url("events"), sse_reader)
                latest = await open_stream(
                    stack, client, live.url("events") + "?" + HOLD, sse_reader
                )
                for events in (full, latest):
                    await events.until(lambda f: f.event == "clients" and f.data["count"] == 2)
                await step(client, live, 12)
                await client.patch(live.url("update_runner"), json={"tick_rate": 7})
                everything = await full.collect(lambda f: f.event == "runner")
                coalesced = await latest.collect(lambda f: f.event == "runner")
    groups = folded(everything)
    sent = [f for f in coalesced if f.event == "tick"]
    assert [f.id for f in sent] == [group[-1].id for group in groups]
    assert len(sent) < 12
    for frame, group in zip(sent, groups, strict=True):
        assert frame.data["tick"] == group[-1].data["tick"]
        assert frame.data["energies"] == group[-1].data["energies"]
        assert frame.data["faults"] == [fault for f in group for fault in f.data["faults"]]
        for kind in ("goals", "behaviours"):
            names = [name for f in group for name in f.data["learned"][kind]]
            assert frame.data["learned"][kind] == list(dict.fromkeys(names))
    # At least one sent tick stands for several ticks with faults (the case merging is for).
    assert any(sum(1 for f in group if f.data["faults"]) > 1 for group in groups)
    assert [f.event for f in coalesced if f.event != "tick"] == [
        f.event for f in everything if f.event != "tick"
    ]


async def test_coalesced_when_reconnecting_with_last_event_id_then_backlog_coalesced(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        url = live.url("events") + "?ticks=latest&every_ms=200"
        async with AsyncExitStack() as outer:
            # A full stream watches the client count: the count published when the
            # coalesced client leaves is an event too, and must come before the ticks
            # it misses (any event sends the held tick first, which would split a run).
            observer = await open_stream(outer, client, live.url("events"), sse_reader)
            await observer.until(lambda f: f.event == "clients")
            async with AsyncExitStack() as stack:
                events = await open_stream(stack, client, url, sse_reader)
                await observer.until(lambda f: f.event == "clients" and f.data["count"] == 2)
                await step(client, live, 1)
                seen = await events.until(lambda f: f.event == "tick")
            await observer.until(lambda f: f.event == "clients" and f.data["count"] == 1)
            await step(client, live, 7)
            async with AsyncExitStack() as stack:
                last = {"Last-Event-ID": str(seen.id)}
                events = await open_stream(stack, client, url, sse_reader, **last)
                frames = await events.collect(lambda f: f.event == "tick" and f.data["tick"] == 8)
    assert seen.data["tick"] == 1
    assert frames[0].event != "snapshot" and frames[0].id > seen.id
    # Missed: tick 1's network, ticks 2-3, goal, network, 4-6, goal, network, 7-8: the
    # newest tick of each run (client counts aside).
    assert [item for item in shape(frames) if item[0] != "clients"] == [
        ("network", None),
        ("tick", 3),
        ("goal", None),
        ("network", None),
        ("tick", 6),
        ("goal", None),
        ("network", None),
        ("tick", 8),
    ]
    ids = [f.id for f in frames]
    assert ids == sorted(ids) and len(set(ids)) == len(ids)


async def test_coalesced_when_running_fast_then_far_fewer_ticks_and_the_newest_last(
    start_live_server: Any, make_settings: Any, sse_reader: Any
) -> None:
    async with serving(start_live_server, make_settings(tick_rate=500.0)) as (live, client):
        with anyio.fail_after(60):
            async with AsyncExitStack() as stack:
                full = await open_stream(stack, client, live.url("events"), sse_reader)
                latest = await open_stream(
                    stack, client, live.url("events") + "?ticks=latest&every_ms=100", sse_reader
                )
                for events in (full, latest):
                    await events.until(lambda f: f.event == "clients" and f.data["count"] == 2)
                started = time.monotonic()
                await client.post(live.url("resume"), json={})
                reached = await full.until(lambda f: f.event == "tick" and f.data["tick"] >= 300)
                await client.post(live.url("pause"), json={})
                elapsed = time.monotonic() - started
                paused = lambda f: f.event == "runner" and not f.data["running"]  # noqa: E731
                everything = await full.collect(paused)
                coalesced = await latest.collect(paused)
    ticks = [f.data["tick"] for f in coalesced if f.event == "tick"]
    others = [f for f in coalesced if f.event != "tick"]
    assert ticks == sorted(set(ticks))
    # At most one per 100 ms, plus one before each other event.
    assert len(ticks) <= elapsed / 0.1 + len(others) + 2
    assert len(ticks) * 2 < 300
    # the pause may land before any tick after the one `until` read
    last_full = max(
        [reached.data["tick"]] + [f.data["tick"] for f in everything if f.event == "tick"]
    )
    assert ticks[-1] == last_full  # flushed before the runner event that paused


@pytest.mark.parametrize(
    ("query", "message"),
    [
        ("ticks=some", "ticks"),
        ("ticks=latest&every_ms=5", "every_ms"),
        ("ticks=latest&every_ms=20000", "every_ms"),
        ("ticks=latest&every_ms=fast", "every_ms"),
        ("every_ms=100", "every_ms applies to ticks=latest only"),
        ("ticks=all&every_ms=100", "every_ms applies to ticks=latest only"),
    ],
)
async def test_events_when_bad_query_then_422_saying_which(
    start_live_server: Any, make_settings: Any, query: str, message: str
) -> None:
    async with serving(start_live_server, make_settings()) as (live, client):
        response = await client.get(live.url("events") + "?" + query)
    assert response.status_code == 422
    assert message in response.json()["detail"]
