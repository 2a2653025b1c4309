"""Browser test of the coalesced event stream (issue 9, item 7): the Network page asks
for ``/api/events?ticks=latest`` and still follows the run, stepped and live; the Charts
page keeps the full stream and has every tick."""

from __future__ import annotations

from typing import Any

import pytest
from playwright.sync_api import Page

pytestmark = pytest.mark.browser


def stream_urls(page: Page) -> list[str]:
    """The event-stream URLs the page asks for when loaded again."""
    urls: list[str] = []
    page.on("request", lambda r: urls.append(r.url) if "/api/events" in r.url else None)
    page.reload()
    page.wait_for_function("() => document.body.dataset.live === 'open'")
    return urls


def page_tick(page: Page) -> int:
    return int(page.evaluate("() => document.body.dataset.tick || -1"))


def test_network_page_when_on_the_coalesced_stream_then_it_follows_steps_and_the_live_run(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(
        scenarios.kitchen(world_map=scenarios.HALL),
        tick_rate=10,
        env={"DBN_START_RUNNING": "false"},
    )
    network = open_page(server.url + "/network")
    charts = open_page(server.url + "/charts")
    assert [u.split("/api/", 1)[1] for u in stream_urls(network)] == [
        "events?ticks=latest&every_ms=500"
    ]
    assert [u.split("/api/", 1)[1] for u in stream_urls(charts)] == ["events"]
    network.wait_for_function(
        "() => window.dbnGraph.getElementById('behaviour:Explore').nonempty()"
    )

    # Stepped: each tick reaches the page (the first of an interval goes out at once, a
    # held one within 500 ms, the Network page's interval), its energies on the graph.
    for expected in (1, 2, 3):
        record = server.api("POST", "/api/runner/step")["tick"]
        tick = record["tick"]
        assert tick == expected
        network.wait_for_function("(t) => Number(document.body.dataset.tick) === t", arg=tick)
        energy = record["energies"]["Explore"]
        shown = network.evaluate(
            "() => window.dbnGraph.getElementById('behaviour:Explore').data('energy')"
        )
        assert shown == pytest.approx(energy)

    # Live: the page's tick moves on while the run goes, and after a pause it shows the
    # run's last tick (the newest tick is sent before the runner event that says paused).
    server.api("PATCH", "/api/runner", {"tick_rate": 40})
    server.api("POST", "/api/runner/resume")
    network.wait_for_function("() => Number(document.body.dataset.tick) >= 15", timeout=30_000)
    seen = page_tick(network)
    network.wait_for_function(
        "(t) => Number(document.body.dataset.tick) > t", arg=seen, timeout=30_000
    )
    server.api("POST", "/api/runner/pause")
    last = server.api("GET", "/api/runner")["tick"]
    network.wait_for_function("(t) => Number(document.body.dataset.tick) === t", arg=last)
    network.wait_for_function(
        "(t) => document.getElementById('tick-number').textContent === String(t)", arg=last
    )
    # Live, the propositions panel showed the newest ticks' state; paused, the world now.
    state = sorted(server.api("GET", "/api/state"))
    network.wait_for_function(
        "(want) => JSON.stringify([...document.querySelectorAll('#proposition-list li')]"
        ".map((li) => li.textContent).sort()) === JSON.stringify(want)",
        arg=state,
    )
    # The Charts page, on the full stream, drew every one of those ticks.
    charts.wait_for_function(
        "(t) => Number(document.body.dataset.lastTick) === t"
        " && Number(document.body.dataset.chartTicks) === t",
        arg=last,
    )
