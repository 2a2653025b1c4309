"""The service under load: persisted vs bare tick, tick rate with SSE and PATCH clients.

Run from the project root (about a minute, 127.0.0.1 only):

    .venv/bin/python -m benchmarks.bench_service [--repeats 3] [--window 4] [--json]

1. **Persisted vs bare tick** (in this process, ``dbn-cake`` seed 0, ticks 1 to
   ``--ticks``): the bare agent (`Agent.tick` in a loop) against the runner's loop
   running as fast as it can (tick rate 1 000) on a fresh SQLite file: each tick under
   the lock, its records taken from the agent, written by the recorder (group commit on
   the event loop), its events published (the agent makes no decision record: the
   service recomputes records on request, `app.web.past.replayed_record`). Wall time
   and the process's CPU time per tick (every thread) are both shown (on a shared,
   loaded machine the CPU time is the steadier measure of what persistence costs).
   Shown beside them, not instead: the bare tick with the decision record switched on
   (what the agent would spend on the record with ``history.store_records``, which
   stores it every tick as before), and the persisted
   tick's CPU time with the loop paced at `PACED_RATE` (each tick its own commit, as at
   20 ticks/s) against the bare tick paced alike (a tick after a pause runs on cold
   caches and costs more than one of a tight loop, bare or not). The process is first
   warmed up and its start-up heap frozen as ``dbn serve`` does
   (`app.web.serve.freeze_heap`), for every measurement alike. Repeats are interleaved
   (bare, bare with record, persisted, paced bare, paced persisted, bare, …); the
   medians of the mean tick times and their ratios to the bare tick are printed.
2. **Tick rate under load**: one ``dbn serve`` subprocess at ``DBN_TICK_RATE=20`` on a
   fresh SQLite file, and in this process (asyncio) the clients of each case:
   ``idle`` (none), ``sse100`` (100 event streams connected before the window),
   ``sse200-burst`` (200 event streams opened together at the start of the window) and
   ``patch30`` (30 clients each PATCHing a goal's motivation in a closed loop, every
   latency recorded). A case's tick rate is the tick counter's growth over the window
   (``GET /api/runner`` before and after); cases are interleaved over the repeats and
   the median rate per case is printed, with PATCH p50/p99 over every PATCH of every
   repeat. Event streams and PATCH clients are raw keep-alive sockets (event streams
   read and count ``event: tick`` frames), so the clients cost little CPU next to the
   server on the same machine.

Targets (issue 8): every case at least 90 % of 20 ticks/s, PATCH p99 at most 250 ms
with 30 clients, the persisted tick at most 1.5 times the bare one.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

TARGET_RATE = 20.0
SCENARIO = "dbn-cake"
URL = re.compile(r"GUI at (http://127\.0\.0\.1:(\d+)/)")


# --- 1. persisted vs bare tick -----------------------------------------------------------


def bare_ticks(
    ticks: int, *, record: bool = False, rate: float | None = None
) -> tuple[float, float]:
    """Mean wall and CPU seconds per `Agent.tick` over ticks 2..`ticks` of a fresh agent;
    with `record`, the agent makes the decision record that ``history.store_records``
    stores (`Agent.record_decisions`); with `rate`, one tick every ``1 / rate`` seconds (the
    process sleeps in between, which is no CPU time)."""
    from app.agent.agent import Agent
    from app.scenarios.loader import load_scenario

    agent = Agent.from_scenario(load_scenario(SCENARIO), seed=0)
    agent.record_decisions = record
    agent.tick()
    started, cpu = time.perf_counter(), time.process_time()
    for index in range(ticks - 1):
        agent.tick()
        if rate is not None:
            time.sleep(max(0.0, started + (index + 1) / rate - time.perf_counter()))
    return (
        (time.perf_counter() - started) / (ticks - 1),
        (time.process_time() - cpu) / (ticks - 1),
    )


async def persisted_ticks(
    ticks: int, folder: Path, index: int, rate: float | None = None
) -> tuple[float, float]:
    """Mean wall and CPU seconds per tick of the runner's loop, as fast as it goes (tick
    rate 1 000) or at `rate`, from its first written tick to tick `ticks`, on a fresh
    SQLite file."""
    from app.settings import Settings
    from app.store.db import make_engine, make_sessionmaker
    from app.store.migrate import upgrade
    from app.web.broadcaster import Broadcaster
    from app.web.runner import MAX_TICK_RATE, Runner

    url = f"sqlite:///{folder / f'persisted-{index}.db'}"
    engine = make_engine(url)
    try:
        upgrade(engine)
        settings = Settings(
            database_url=url, scenario=SCENARIO, seed=0, tick_rate=rate or MAX_TICK_RATE
        )
        runner = Runner(
            settings=settings, sessions=make_sessionmaker(engine), broadcaster=Broadcaster()
        )
        done = asyncio.Event()
        times: dict[int, tuple[float, float]] = {}

        def written(outcome: Any) -> None:
            times[outcome.record.tick] = (time.perf_counter(), time.process_time())
            if outcome.record.tick >= ticks:
                runner.running = False
                done.set()

        runner.hooks.append(written)
        await runner.start()
        try:
            await asyncio.wait_for(done.wait(), 120)
        finally:
            await runner.stop()
        if runner.error_count:
            raise RuntimeError(f"ticks failed: {runner.last_error}")
    finally:
        engine.dispose()
    (wall_1, cpu_1), (wall_n, cpu_n) = times[1], times[ticks]
    return (wall_n - wall_1) / (ticks - 1), (cpu_n - cpu_1) / (ticks - 1)


PACED_RATE = 200.0
"""The tick rate of the paced persisted run: the loop waits between ticks, so each tick
is written alone, in its own commit, as at the service's 20 ticks/s."""


def tick_costs(ticks: int, repeats: int, folder: Path | None = None) -> dict[str, Any]:
    """Section 1 (module docstring): medians over `repeats` interleaved repeats."""
    if folder is None:
        with tempfile.TemporaryDirectory(prefix="dbn-bench-") as tmp:
            return tick_costs(ticks, repeats, Path(tmp))
    from app.web.serve import freeze_heap

    # warmed up (imports, first compilations) and set up as `dbn serve` sets itself up
    bare_ticks(10)
    asyncio.run(persisted_ticks(10, folder, -1))
    freeze_heap()
    bare: list[tuple[float, float]] = []
    recording: list[tuple[float, float]] = []
    persisted: list[tuple[float, float]] = []
    paced: list[tuple[float, float]] = []
    paced_bare: list[tuple[float, float]] = []
    for index in range(repeats):
        bare.append(bare_ticks(ticks))
        recording.append(bare_ticks(ticks, record=True))
        persisted.append(asyncio.run(persisted_ticks(ticks, folder, index)))
        paced_bare.append(bare_ticks(ticks, rate=PACED_RATE))
        paced.append(asyncio.run(persisted_ticks(ticks, folder, repeats + index, PACED_RATE)))

    def median_ms(values: list[tuple[float, float]], part: int) -> float:
        return statistics.median(v[part] for v in values) * 1e3

    out: dict[str, Any] = {"ticks": ticks, "repeats": repeats}
    for part, name in ((0, "wall"), (1, "cpu")):
        out[f"bare_{name}_ms"] = round(median_ms(bare, part), 3)
        out[f"recording_{name}_ms"] = round(median_ms(recording, part), 3)
        out[f"persisted_{name}_ms"] = round(median_ms(persisted, part), 3)
        out[f"ratio_{name}"] = round(median_ms(persisted, part) / median_ms(bare, part), 3)
        out[f"ratio_recording_{name}"] = round(
            median_ms(recording, part) / median_ms(bare, part), 3
        )
    out["paced_bare_cpu_ms"] = round(median_ms(paced_bare, 1), 3)
    out["paced_cpu_ms"] = round(median_ms(paced, 1), 3)
    out["ratio_paced_cpu"] = round(median_ms(paced, 1) / median_ms(paced_bare, 1), 3)
    return out


# --- 2. tick rate under load -------------------------------------------------------------


class Service:
    """``dbn serve`` on a fresh file in `folder`, output to files there, always killed."""

    def __init__(self, folder: Path) -> None:
        self.out = folder / "serve.out"
        env = {
            **os.environ,
            "DBN_TICK_RATE": str(TARGET_RATE),
            "DBN_SCENARIO": SCENARIO,
            "DBN_HISTORY__CLIENT_QUEUE": "1024",
        }
        with self.out.open("w") as out:
            self.process = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "app.cli",
                    "serve",
                    "--port",
                    "0",
                    "--db",
                    str(folder / "service.db"),
                ],
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
            )
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            match = URL.search(self.out.read_text())
            if match:
                self.base, self.port = match.group(1).rstrip("/"), int(match.group(2))
                return
            if self.process.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        raise RuntimeError(f"dbn serve did not start:\n{self.out.read_text()[-2000:]}")

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)


class SSEClient:
    """A raw-socket event stream that counts the ``tick`` events it receives."""

    def __init__(self) -> None:
        self.ticks = 0
        self.snapshot = asyncio.Event()
        self._writer: asyncio.StreamWriter | None = None

    async def run(self, port: int) -> None:
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        self._writer = writer
        writer.write(
            f"GET /api/events HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
            "Accept: text/event-stream\r\n\r\n".encode()
        )
        tail = b""
        while True:
            chunk = await reader.read(65_536)
            if not chunk:
                return
            data = tail + chunk
            if b"event: snapshot" in data:
                self.snapshot.set()
            self.ticks += data.count(b"event: tick")
            tail = data[-32:]

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()


async def tick_of(client: httpx.AsyncClient) -> int:
    return int((await client.get("/api/runner")).json()["tick"])


async def measure(client: httpx.AsyncClient, window: float) -> float:
    """Ticks per second over `window` seconds."""
    first, started = await tick_of(client), time.perf_counter()
    await asyncio.sleep(window)
    last, ended = await tick_of(client), time.perf_counter()
    return (last - first) / (ended - started)


async def with_streams(
    client: httpx.AsyncClient, port: int, window: float, count: int, burst: bool
) -> dict[str, Any]:
    streams = [SSEClient() for _ in range(count)]
    tasks = [asyncio.create_task(s.run(port)) for s in streams]
    try:
        if burst:  # the window starts as they all connect
            rate = await measure(client, window)
            connected = sum(s.snapshot.is_set() for s in streams)
        else:
            await asyncio.wait_for(asyncio.gather(*(s.snapshot.wait() for s in streams)), 30)
            connected = count
            before = [s.ticks for s in streams]
            rate = await measure(client, window)
        received = min(s.ticks for s in streams)
        if not burst:
            received = min(s.ticks - b for s, b in zip(streams, before, strict=True))
        return {"rate": rate, "connected": connected, "min_ticks_received": received}
    finally:
        for stream in streams:
            stream.close()
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)


async def raw_patch(
    reader: asyncio.StreamReader, writer: asyncio.StreamWriter, port: int, path: str, body: bytes
) -> int:
    """One PATCH on a kept-alive connection; returns the status code."""
    writer.write(
        f"PATCH {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
        f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n\r\n".encode()
        + body
    )
    head = await reader.readuntil(b"\r\n\r\n")
    length = 0
    for line in head.split(b"\r\n"):
        if line.lower().startswith(b"content-length:"):
            length = int(line.split(b":", 1)[1])
    await reader.readexactly(length)
    return int(head.split(b" ", 2)[1])


async def with_patches(
    client: httpx.AsyncClient, port: int, window: float, count: int, latencies: list[float]
) -> dict[str, Any]:
    goals = (await client.get("/api/goals")).json()
    path = f"/api/goals/{goals[0]['id']}"
    stop = asyncio.Event()
    statuses: dict[int, int] = {}

    async def patcher(index: int) -> None:
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        try:
            value = 0
            while not stop.is_set():
                value += 1
                body = json.dumps({"motivation": 0.5 + ((index * 7 + value) % 50) / 100})
                started = time.perf_counter()
                status = await raw_patch(reader, writer, port, path, body.encode())
                latencies.append(time.perf_counter() - started)
                statuses[status] = statuses.get(status, 0) + 1
        finally:
            writer.close()

    tasks = [asyncio.create_task(patcher(i)) for i in range(count)]
    try:
        await asyncio.sleep(0.5)  # every client in its loop
        rate = await measure(client, window)
    finally:
        stop.set()
        await asyncio.gather(*tasks, return_exceptions=True)
    return {"rate": rate, "statuses": statuses}


async def load_cases(base: str, port: int, window: float, repeats: int) -> dict[str, Any]:
    latencies: list[float] = []
    cases: dict[str, Callable[[httpx.AsyncClient], Any]] = {
        "idle": lambda c: measure(c, window),
        "sse100": lambda c: with_streams(c, port, window, 100, burst=False),
        "sse200-burst": lambda c: with_streams(c, port, window, 200, burst=True),
        "patch30": lambda c: with_patches(c, port, window, 30, latencies),
    }
    rates: dict[str, list[float]] = {name: [] for name in cases}
    details: dict[str, list[Any]] = {name: [] for name in cases}
    async with httpx.AsyncClient(base_url=base, timeout=30) as client:
        deadline = time.monotonic() + 30
        while await tick_of(client) < 5:  # the service is up and ticking
            if time.monotonic() > deadline:
                raise RuntimeError("the service does not tick")
            await asyncio.sleep(0.1)
        for _ in range(repeats):
            for name, case in cases.items():
                outcome = await case(client)
                rate = outcome if isinstance(outcome, float) else outcome.pop("rate")
                rates[name].append(rate)
                if not isinstance(outcome, float):
                    details[name].append(outcome)
                await asyncio.sleep(0.5)  # let the streams close
    ordered = sorted(latencies)

    def percentile(p: float) -> float:
        return ordered[min(len(ordered) - 1, int(p * len(ordered)))] * 1e3 if ordered else 0.0

    return {
        "target_rate": TARGET_RATE,
        "window_s": window,
        "repeats": repeats,
        "rates": {name: round(statistics.median(values), 2) for name, values in rates.items()},
        "all_rates": {name: [round(v, 2) for v in values] for name, values in rates.items()},
        "details": details,
        "patches": len(ordered),
        "patch_p50_ms": round(percentile(0.50), 1),
        "patch_p99_ms": round(percentile(0.99), 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=150, help="ticks per tick-cost repeat")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats")
    parser.add_argument("--window", type=float, default=4.0, help="seconds per load case")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="dbn-bench-") as tmp:
        folder = Path(tmp)
        costs = tick_costs(args.ticks, args.repeats, folder)
        service = Service(folder)
        try:
            load = asyncio.run(load_cases(service.base, service.port, args.window, args.repeats))
        finally:
            service.stop()
    report = {"tick": costs, "load": load, "seconds": round(time.perf_counter() - started, 1)}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"tick, {SCENARIO} seed 0, ticks 1-{costs['ticks']}, median of {costs['repeats']}:")
    for name in ("wall", "cpu"):
        print(
            f"  {name:4}  bare agent tick {costs[f'bare_{name}_ms']:7.2f} ms   persisted tick "
            f"{costs[f'persisted_{name}_ms']:7.2f} ms   ratio {costs[f'ratio_{name}']:.2f}"
            f"   (bare tick with the decision record {costs[f'recording_{name}_ms']:.2f} ms,"
            f" ratio {costs[f'ratio_recording_{name}']:.2f})"
        )
    print(
        f"  cpu paced at {PACED_RATE:g} ticks/s (one commit per tick): bare agent tick "
        f"{costs['paced_bare_cpu_ms']:.2f} ms   persisted tick {costs['paced_cpu_ms']:.2f} ms"
        f"   ratio {costs['ratio_paced_cpu']:.2f}"
    )
    print(f"tick rate (target {TARGET_RATE:g}/s), median of {load['repeats']} x {args.window:g} s:")
    for name, rate in load["rates"].items():
        share = rate / TARGET_RATE * 100
        print(f"  {name:14} {rate:6.2f} ticks/s  ({share:5.1f} %)  all: {load['all_rates'][name]}")
    print(
        f"PATCH with 30 clients: {load['patches']} requests, "
        f"p50 {load['patch_p50_ms']} ms, p99 {load['patch_p99_ms']} ms"
    )
    print(f"({report['seconds']} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
