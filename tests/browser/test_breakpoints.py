"""Breakpoints and forcing in the GUI (issue 9 item 4): a breakpoint set in the panel
pauses the run with a banner on every page, and a behaviour forced from the panel is
marked in the network view, counted down and selected."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

from tests.browser.test_accessibility import axe_violations

pytestmark = pytest.mark.browser

DISCOVERY_TIMEOUT_MS = 60_000


def open_panel(page: Page) -> None:
    panel = page.locator("#control-panel")
    if panel.get_attribute("open") is None:
        page.locator("#control-panel > summary").click()
    expect(page.locator("#breakpoint-form")).to_be_visible()


def node_classes(page: Page, name: str) -> list[str]:
    classes: list[str] = page.evaluate(
        "(id) => { const n = window.dbnGraph.getElementById(id); "
        "return n.empty() ? [] : n.classes(); }",
        f"behaviour:{name}",
    )
    return classes


def test_breakpoint_set_in_the_gui_pauses_the_run_and_a_forced_behaviour_runs(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    # In the hall the robot reads the kitchen's tag while exploring and first goes to the
    # kitchen at tick 15, with cells still unexplored (Explore stays executable).
    server = live_server(
        scenarios.kitchen(world_map=scenarios.HALL),
        tick_rate=10,
        env={"DBN_START_RUNNING": "false"},
    )
    network = open_page(server.url + "/network")
    goals = open_page(server.url + "/")
    open_panel(network)
    network.select_option("#bp-kind", "behaviour_selected")
    network.fill("#bp-name", "Go to Kitchen")
    network.click("#bp-add")
    listed = network.locator("#breakpoint-list li[data-breakpoint='1']")
    expect(listed).to_contain_text("Go to Kitchen is selected")
    assert server.api("GET", "/api/breakpoints")[0]["behaviour"] == "Go to Kitchen"
    network.click("#btn-resume")

    # The run pauses when the robot first goes to the kitchen, and every page says so.
    for page in (network, goals):
        banner = page.locator("#breakpoint-banner")
        expect(banner).to_be_visible(timeout=DISCOVERY_TIMEOUT_MS)
        expect(page.locator("#breakpoint-text")).to_contain_text("Go to Kitchen selected")
        expect(page.locator("#runner-state")).to_have_text("paused")
    hit = server.api("GET", "/api/control")["last_hit"]
    runner = server.api("GET", "/api/runner")
    assert (runner["running"], runner["tick"]) == (False, hit["tick"])
    expect(network.locator("#breakpoint-text")).to_contain_text(f"tick {hit['tick']}")
    expect(listed).to_contain_text("hit once")
    goals.screenshot(path=screenshot_dir / "goals-breakpoint-banner.png")
    # The banner and the open panel are accessible and fit a phone's width.
    open_panel(goals)
    for width in (1280, 375):
        goals.set_viewport_size({"width": width, "height": 800})
        assert axe_violations(goals) == [], width
        assert goals.evaluate("() => document.scrollingElement.scrollWidth") <= width

    # Force Explore for 3 ticks (the robot would heat the oven next): listed with the
    # ticks left, marked on the graph, and selected.
    expect(network.locator("#force-behaviour option[value='Explore']")).to_be_attached()
    network.select_option("#force-behaviour", "Explore")
    network.fill("#force-ticks", "3")
    network.click("#btn-force")
    forced = network.locator("#forced-list li[data-behaviour='Explore']")
    expect(forced).to_contain_text("Explore: 3 ticks left")
    expect(goals.locator("#control-summary")).to_contain_text("Explore forced (3)")
    network.wait_for_function(
        "() => window.dbnGraph.getElementById('behaviour:Explore').hasClass('forced')"
    )
    network.click("#btn-step")
    expect(forced).to_contain_text("Explore: 2 ticks left")
    stepped = server.api("GET", f"/api/history?after={hit['tick']}")
    assert [t["selected"] for t in stepped] == ["Explore"]
    network.wait_for_function(f"() => document.body.dataset.tick === '{hit['tick'] + 1}'")
    network.screenshot(path=screenshot_dir / "network-forced-behaviour.png", full_page=True)

    # Cancel the force: the list and the mark go.
    forced.locator("button").click()
    expect(network.locator("#forced-list")).to_contain_text("Nothing forced or forbidden.")
    network.wait_for_function(
        "() => !window.dbnGraph.getElementById('behaviour:Explore').hasClass('forced')"
    )
    assert "forced" not in node_classes(network, "Explore")

    # Resume from the banner: it goes on every page.
    network.click("#breakpoint-resume")
    for page in (network, goals):
        expect(page.locator("#breakpoint-banner")).to_be_hidden()
        expect(page.locator("#runner-state")).to_have_text("running")
