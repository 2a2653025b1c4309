"""Browser test of the behaviour-net page's Sub-networks panel (`static/js/subnetworks.js`):
the breakfast world's nested networks are drawn and follow the ticks."""

from __future__ import annotations

import re
from typing import Any

import pytest
from playwright.sync_api import expect

pytestmark = pytest.mark.browser

LEAVES = {
    "Go to Teabag",
    "Pick up Teabag",
    "Go to Kettle",
    "Brew Tea",
    "Go to Bread",
    "Pick up Bread",
    "Go to Toaster",
    "Toast Bread",
}


def test_network_page_when_a_high_level_behaviour_runs_then_its_sub_networks_are_drawn(
    live_server: Any, open_page: Any
) -> None:
    server = live_server("breakfast", tick_rate=10)
    page = open_page(server.url + "/network")
    # Make Breakfast, and inside it Make Tea and Make Toast: three nested boxes
    page.wait_for_function("() => document.body.dataset.subnetworks === '3'", timeout=30_000)
    panel = page.locator("#subnetworks")
    expect(panel).to_be_visible()
    boxes = panel.locator("details.subnetwork")
    expect(boxes).to_have_count(3)
    expect(boxes.nth(0).locator(":scope > summary strong")).to_have_text("Make Breakfast")
    # the robot keeps running: a sub-goal may already hold when the page is read
    expect(boxes.nth(0).locator(":scope > .subnetwork-goals li")).to_have_text(
        [
            re.compile(r"^Tea \(Tea Made\): (open|holds)$"),
            re.compile(r"^Toast \(Toast Made\): (open|holds)$"),
        ]
    )
    names = boxes.nth(1).locator(":scope > table tbody tr td:first-child").all_text_contents()
    assert names == ["Go to Teabag", "Pick up Teabag", "Go to Kettle", "Brew Tea"]
    # once a low-level behaviour acts, the panel names it and marks the running networks
    page.wait_for_function(
        "(leaves) => leaves.includes(document.getElementById('subnetwork-executed').textContent)",
        arg=sorted(LEAVES),
        timeout=40_000,
    )
    expect(boxes.nth(0).locator(":scope > summary .badge")).to_have_text("running")
