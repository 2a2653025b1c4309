"""Browser test of the compare page: a fork and the run it came from, side by side."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import expect

pytestmark = pytest.mark.browser

WCAG = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]


def axe_violations(page: Any) -> list[str]:
    page.add_script_tag(url="/static/vendor/axe-core/axe.min.js")
    result: dict[str, Any] = page.evaluate(
        "(tags) => axe.run(document, { runOnly: { type: 'tag', values: tags } })", WCAG
    )
    return [v["id"] for v in result["violations"]]


def test_compare_page_when_run_forked_then_both_runs_charted_with_text_alternatives(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=20)
    server.wait_for(lambda: server.api("GET", "/api/runner")["tick"] >= 12, "12 ticks", 60)
    server.api("POST", "/api/runner/pause", {})
    fork = server.api("POST", "/api/runs/fork", {"tick": 5, "params": {"theta": 3}})
    assert fork["origin_run_id"] == 1
    for _ in range(4):
        server.api("POST", "/api/runner/step", {})
    page = open_page(server.url + "/compare")
    expect(page.locator("#compare-left-heading")).to_contain_text("run 1")
    expect(page.locator("#compare-right-heading")).to_contain_text("fork of run 1 at tick 5")
    expect(page.locator("#compare-right-origin")).to_contain_text('"theta":3')
    expect(page.locator("#compare-left-caption")).to_contain_text("Ticks 1 to")
    expect(page.locator("#compare-right-caption")).to_contain_text("Ticks 5 to 8")
    for side in ("left", "right"):
        expect(page.locator(f"#compare-{side}-chart canvas").first).to_be_visible()
        expect(page.locator(f"#compare-{side}-chart")).to_have_attribute("role", "img")
    assert axe_violations(page) == []
    page.screenshot(path=screenshot_dir / "compare.png", full_page=True)
