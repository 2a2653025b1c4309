"""Browser test of the Runs page: the store's runs listed newest first, a past run opened
read-only (its goals, tags, energy chart and CSV link from ``?run=``), no axe violation and
no sideways scroll at 375 px."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import expect

from tests.browser.test_accessibility import axe_violations

pytestmark = pytest.mark.browser


def test_runs_page_when_a_run_was_reset_then_old_run_opens_read_only(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=20)
    server.wait_for(lambda: server.goal("Bake Cake"), "the kitchen's goal", 60)
    old = server.api("POST", "/api/runner/pause")
    old_ticks = len(server.api("GET", "/api/history?limit=5000"))
    server.api("POST", "/api/runner/reset", {"scenario": old["scenario"], "seed": 5})
    page = open_page(server.url + "/runs")
    rows = page.locator("#runs-body tr")
    expect(rows).to_have_count(2)
    expect(rows.nth(0)).to_contain_text("Open (live run)")
    old_row = page.locator(f'#runs-body tr[data-run="{old["run_id"]}"]')
    expect(old_row).to_contain_text(f"{old_ticks} (1–{old_ticks})")
    old_row.get_by_role("link", name="Open").click()
    expect(page).to_have_url(f"{server.url}/runs?run={old['run_id']}")
    expect(page.locator("#run-view")).to_be_visible()
    expect(page.locator("#run-goals")).to_contain_text("Bake Cake")
    expect(page.locator("#run-tags")).to_contain_text("kitchen")
    expect(page.locator("#run-chart canvas").first).to_be_visible()
    csv = page.locator("#run-csv")
    expect(csv).to_have_attribute("href", f"/api/history.csv?run={old['run_id']}")
    assert page.locator("#run-view button").count() == 0  # nothing there changes the run
    for width in (1280, 375):
        page.set_viewport_size({"width": width, "height": 800})
        page.wait_for_timeout(500)
        assert axe_violations(page) == [], width
        scroll_width = page.evaluate("() => document.scrollingElement.scrollWidth")
        assert scroll_width <= width, scroll_width
    page.screenshot(path=screenshot_dir / "runs.png", full_page=True)
    reopened = open_page(f"{server.url}/runs?run={old['run_id']}")  # a link opens it too
    expect(reopened.locator("#run-goals")).to_contain_text("Bake Cake")
