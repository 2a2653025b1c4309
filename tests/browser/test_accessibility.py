"""Browser tests of accessibility (issue 9, item 8): axe-core finds no WCAG 2.1 A/AA
violation on any page, no page scrolls sideways at 375 px, the canvases and the graph
have text alternatives, and the network's nodes are reachable by keyboard."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

pytestmark = pytest.mark.browser

PAGES = {"goals": "/", "network": "/network", "map": "/map", "charts": "/charts"}
WCAG = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]


def axe_violations(page: Page) -> list[dict[str, Any]]:
    """Run the vendored axe-core (served by the app itself, so a CSP allows it)."""
    page.add_script_tag(url="/static/vendor/axe-core/axe.min.js")
    result: dict[str, Any] = page.evaluate(
        "(tags) => axe.run(document, { runOnly: { type: 'tag', values: tags } })", WCAG
    )
    return [
        {"id": v["id"], "nodes": [n["target"] for n in v["nodes"]][:5]}
        for v in result["violations"]
    ]


@pytest.mark.parametrize("width", [1280, 375])
def test_every_page_when_checked_by_axe_then_no_violation_and_no_sideways_scroll(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path, width: int
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=10)
    server.wait_for(lambda: server.goal("Bake Cake"), "the kitchen's goal", 60)
    for name, path in PAGES.items():
        page = open_page(server.url + path)
        page.set_viewport_size({"width": width, "height": 800})
        expect(page.locator("#live-status")).to_have_attribute("data-state", "open")
        page.wait_for_timeout(1500)
        assert axe_violations(page) == [], name
        scroll_width = page.evaluate("() => document.scrollingElement.scrollWidth")
        assert scroll_width <= width, (name, scroll_width)
        suffix = "" if width == 1280 else f"-{width}"
        page.screenshot(path=screenshot_dir / f"{name}{suffix}.png", full_page=True)


def test_canvases_and_graph_when_drawn_then_they_have_text_alternatives(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    # Stepped, not running: the hall is explored within about 40 ticks, and once every
    # goal is done the network is empty (the page says so) and has no node to list.
    server = live_server(
        scenarios.kitchen(world_map=scenarios.HALL),
        tick_rate=10,
        env={"DBN_START_RUNNING": "false"},
    )
    for _ in range(5):
        server.api("POST", "/api/runner/step")
    charts = open_page(server.url + "/charts")
    for box in ("#energy-chart", "#selected-chart"):
        expect(charts.locator(box)).to_have_attribute("role", "img")
        expect(charts.locator(box)).to_have_attribute("aria-label", re.compile(r"\S"))
    expect(charts.locator("#chart-summary-body tr").first).to_contain_text("Explore")
    network = open_page(server.url + "/network")
    expect(network.locator("#graph")).to_have_attribute("role", "img")
    # the first layout can take seconds on a loaded machine
    expect(network.locator("#node-table-body")).to_contain_text("Explore", timeout=20_000)
    world = open_page(server.url + "/map")
    expect(world.locator("#map-canvas")).to_have_attribute("role", "img")
    expect(world.locator("#explored-count")).not_to_have_text("–")


def test_network_nodes_when_tabbed_through_then_each_is_reachable_by_keyboard(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=10)
    server.api("POST", "/api/runner/pause")
    page = open_page(server.url + "/network")
    page.wait_for_function("() => window.dbnGraph.nodes().length > 0")
    names = set(page.evaluate("() => window.dbnGraph.nodes().map((n) => n.data('name'))"))
    reached: set[str] = set()
    for _ in range(200):
        page.keyboard.press("Tab")
        focused = page.evaluate(
            "() => document.activeElement.closest('#node-table-body')"
            " ? document.activeElement.textContent : null"
        )
        if focused:
            reached.add(focused)
        if reached == names:
            break
    assert reached == names
