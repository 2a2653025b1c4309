"""Browser benchmark of the GUI's live pages (issue 9, item 7), in real headless Chromium.

Starts `dbn serve` on 127.0.0.1 (a temporary SQLite file, scenario `dbn-cake-thesis`, or
``DBN_BENCH_SCENARIO``), lets the run reach `--window` ticks at full speed, then sets
`--rate` ticks per second and measures, in Playwright-driven Chromium (Debian's
/usr/bin/chromium):

- Charts page: time from navigation start until the whole window is drawn (the first
  animation frame after the page sets ``body[data-history-loaded]`` and
  ``data-chart-ticks``, read in the page; also the driver's wall time from `goto` until it
  sees that, which adds its own round trips), bytes the page loaded
  (Resource Timing, encoded bodies), then for `--seconds` while live: frames per second
  and the 95th percentile of frame
  times (requestAnimationFrame deltas), and long tasks (PerformanceObserver, > 50 ms).
- Network page: its main thread's busy share while live, from CDP
  ``Performance.getMetrics`` (TaskDuration over wall time), and its long tasks; the same
  for the Goals page, which only follows the stream, as the baseline of the same run
  (what any page pays for 100 events a second and its frames).

The pages open the event stream as the GUI does: the Charts page the full stream, the
others the coalesced one (``/api/events?ticks=latest``: at most one tick event per 250 ms
on the Network page, per 100 ms on the Goals page; `app.web.coalescing`).

Each measurement is repeated `--repeats` times, interleaved, and the median printed;
`--json` prints one JSON document. Everything is bounded: the server is stopped at the end
(or when this process dies), every wait has a timeout.

    .venv/bin/python -m benchmarks.bench_gui [--rate 100] [--window 3000] [--seconds 8]
        [--repeats 3] [--json]

The server is the one of the interpreter running this (its installed `app`): run with
another checkout's interpreter, it measures that checkout's server and pages.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx

CHROMIUM = os.environ.get("DBN_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
]
SCENARIO = os.environ.get("DBN_BENCH_SCENARIO", "dbn-cake-thesis")
START_TIMEOUT_S = 30.0
FILL_TIMEOUT_S = 240.0

_CHILD = (
    "import ctypes, runpy, signal, sys\n"
    "try:\n"
    "    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG\n"
    "except (OSError, AttributeError):\n"
    "    pass\n"
    "sys.argv[0] = 'dbn'\n"
    "runpy.run_module('app.cli', run_name='__main__', alter_sys=True)\n"
)

# Frame times and long tasks, recorded from the moment the script is evaluated.
PROBE = """() => {
  window.__bench = { frames: [], longTasks: [] };
  let last = performance.now();
  const frame = (now) => {
    window.__bench.frames.push(now - last);
    last = now;
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
  new PerformanceObserver((list) => {
    for (const entry of list.getEntries()) window.__bench.longTasks.push(entry.duration);
  }).observe({ type: "longtask", buffered: false });
}"""


def _drain(stream: Any) -> None:
    for _ in stream:
        pass


@contextlib.contextmanager
def serve(folder: Path, tick_rate: float) -> Iterator[str]:
    """`dbn serve` in a subprocess on a free port; yields its URL, stops it at the end."""
    command = [sys.executable, "-c", _CHILD, "serve", "--host", "127.0.0.1", "--port", "0"]
    command += ["--db", str(folder / "bench.db"), "--scenario", SCENARIO, "--seed", "0"]
    env = {**os.environ, "DBN_TICK_RATE": str(tick_rate), "PYTHONUNBUFFERED": "1"}
    log = (folder / "server.log").open("w", encoding="utf-8")
    process = subprocess.Popen(
        command, cwd=folder, env=env, stdout=subprocess.PIPE, stderr=log, text=True
    )
    try:
        assert process.stdout is not None
        deadline = time.monotonic() + START_TIMEOUT_S
        url = None
        while url is None and time.monotonic() < deadline:
            line = process.stdout.readline()
            if not line:
                break
            if line.startswith("dbn: GUI at "):
                url = line.split()[3].rstrip("/")
        if url is None:
            raise RuntimeError(f"`dbn serve` printed no URL; see {folder / 'server.log'}")
        # The access log goes to stdout: read it on, or the server blocks once the pipe
        # is full (a few hundred requests).
        threading.Thread(target=_drain, args=(process.stdout,), daemon=True).start()
        yield url
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)
        log.close()


def fill(client: httpx.Client, url: str, window: int, rate: float) -> None:
    """Run at full speed until the run has `window` ticks, then at `rate` ticks/s."""
    client.patch(url + "/api/runner", json={"tick_rate": 1000}).raise_for_status()
    client.post(url + "/api/runner/resume", json={}).raise_for_status()
    deadline = time.monotonic() + FILL_TIMEOUT_S
    while client.get(url + "/api/runner").json()["tick"] < window:
        if time.monotonic() > deadline:
            raise RuntimeError(f"the run did not reach {window} ticks in {FILL_TIMEOUT_S:.0f} s")
        time.sleep(0.5)
    client.patch(url + "/api/runner", json={"tick_rate": rate}).raise_for_status()


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


# In the page, from navigation start (performance.now()): the first animation frame after
# the page says the whole window is in its charts (the frame that paints it).
DRAWN = """(n) => {
  window.__drawn = null;
  const check = () => {
    const body = document.body;
    if (window.__drawn !== null || !body || body.dataset.historyLoaded !== 'true'
        || Number(body.dataset.chartTicks || 0) < n) return;
    window.__drawn = -1;
    requestAnimationFrame(() => { window.__drawn = performance.now(); });
  };
  new MutationObserver(check).observe(document, {
    attributes: true, subtree: true, attributeFilter: ['data-history-loaded', 'data-chart-ticks'],
  });
}"""


def measure_charts(browser: Any, url: str, window: int, seconds: float) -> dict[str, float]:
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    page = context.new_page()
    ticks = min(window, 3000)
    page.add_init_script(f"({DRAWN})({ticks})")
    started = time.monotonic()
    page.goto(url + "/charts")
    page.wait_for_function("() => window.__drawn > 0", timeout=30_000)
    loaded_s = time.monotonic() - started
    drawn_s = page.evaluate("() => window.__drawn") / 1000
    loaded_bytes = page.evaluate(
        "() => performance.getEntriesByType('navigation').concat("
        "performance.getEntriesByType('resource'))"
        ".reduce((sum, e) => sum + (e.encodedBodySize || 0), 0)"
    )
    page.evaluate(PROBE)
    page.wait_for_timeout(seconds * 1000)
    data = page.evaluate("() => window.__bench")
    ticks_seen = page.evaluate("() => Number(document.body.dataset.lastTick || 0)")
    context.close()
    frames = data["frames"][1:]
    return {
        "drawn_s": drawn_s,
        "load_s": loaded_s,
        "load_kB": loaded_bytes / 1000,
        "fps": len(frames) / (sum(frames) / 1000) if frames else 0.0,
        "p95_frame_ms": percentile(frames, 0.95),
        "long_tasks_ms": sum(data["longTasks"]),
        "last_tick": float(ticks_seen),
    }


def measure_network(
    browser: Any, url: str, seconds: float, path: str = "/network"
) -> dict[str, float]:
    """Main-thread share of the Network page while live, or of the page at `path` (the
    Goals page `/`, which only follows the stream: the baseline of the same run)."""
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    page = context.new_page()
    page.goto(url + path)
    if path == "/network":
        page.wait_for_function("() => Number(document.body.dataset.nodes || 0) > 0", timeout=30_000)
    else:
        page.wait_for_function("() => document.body.dataset.live === 'open'", timeout=30_000)
    page.wait_for_timeout(1000)  # the first layout is done and settled
    cdp = context.new_cdp_session(page)
    cdp.send("Performance.enable", {"timeDomain": "threadTicks"})

    def task_duration() -> float:
        metrics = cdp.send("Performance.getMetrics")["metrics"]
        return float(next(m["value"] for m in metrics if m["name"] == "TaskDuration"))

    page.evaluate(PROBE)
    before, wall = task_duration(), time.monotonic()
    page.wait_for_timeout(seconds * 1000)
    busy, elapsed = task_duration() - before, time.monotonic() - wall
    data = page.evaluate("() => window.__bench")
    context.close()
    frames = data["frames"][1:]
    return {
        "main_thread_pct": 100 * busy / elapsed,
        "fps": len(frames) / (sum(frames) / 1000) if frames else 0.0,
        "long_tasks_ms": sum(data["longTasks"]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--rate", type=float, default=100.0, help="ticks per second while measuring"
    )
    parser.add_argument(
        "--window", type=int, default=3000, help="ticks in the run before measuring"
    )
    parser.add_argument("--seconds", type=float, default=8.0, help="length of one live measurement")
    parser.add_argument(
        "--repeats", type=int, default=3, help="interleaved repeats (median printed)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="dbn-bench-gui-") as tmp, serve(Path(tmp), 100) as url:
        client = httpx.Client(timeout=10)
        fill(client, url, args.window, args.rate)
        charts: list[dict[str, float]] = []
        network: list[dict[str, float]] = []
        baseline: list[dict[str, float]] = []
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(
                executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS
            )
            for _ in range(args.repeats):
                charts.append(measure_charts(browser, url, args.window, args.seconds))
                network.append(measure_network(browser, url, args.seconds))
                baseline.append(measure_network(browser, url, args.seconds, path="/"))
            browser.close()
        tick_start = client.get(url + "/api/runner").json()["tick"]
        time.sleep(2)
        achieved = (client.get(url + "/api/runner").json()["tick"] - tick_start) / 2
        client.close()
    result = {
        "rate": args.rate,
        "achieved_ticks_per_s": achieved,
        "window": args.window,
        "charts": {k: statistics.median(r[k] for r in charts) for k in charts[0]},
        "network": {k: statistics.median(r[k] for r in network) for k in network[0]},
        "baseline_goals_page": {k: statistics.median(r[k] for r in baseline) for k in baseline[0]},
        "repeats": args.repeats,
    }
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    c, n = result["charts"], result["network"]
    print(
        f"server: {args.rate:g} ticks/s asked, {achieved:.0f} achieved; window {args.window} ticks"
    )
    print(
        f"charts:  data on screen {c['drawn_s']:.2f} s from navigation start "
        f"({c['load_s']:.2f} s as the driver sees it, {c['load_kB']:.0f} kB), "
        f"{c['fps']:.1f} fps, p95 frame {c['p95_frame_ms']:.1f} ms, "
        f"long tasks {c['long_tasks_ms']:.0f} ms in {args.seconds:g} s"
    )
    print(
        f"network: main thread {n['main_thread_pct']:.1f} %, {n['fps']:.1f} fps, "
        f"long tasks {n['long_tasks_ms']:.0f} ms in {args.seconds:g} s"
    )
    b = result["baseline_goals_page"]
    ratio = n["main_thread_pct"] / b["main_thread_pct"]
    print(
        f"baseline (Goals page, follows the stream only): main thread "
        f"{b['main_thread_pct']:.1f} %; Network page {ratio:.2f}×"
    )
    print(f"(medians of {args.repeats} interleaved repeats)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
