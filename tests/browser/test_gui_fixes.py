"""Browser tests of the bugs fixed by issue 9, item 6, and of the Charts page's history.

Approve keeps the motivation just typed; a goal waiting for approval is announced on
every page; a stale command (412, goal versions) shows the newer goal instead of
overwriting it; the Charts page never scrolls itself, keeps its marker list bounded and
draws the goal events of the history (not only those seen live).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, Route, expect

pytestmark = pytest.mark.browser

DISCOVERY_TIMEOUT_MS = 40_000


def card(page: Page, column: str, name: str) -> Any:
    return page.locator(f"#{column}-goals .goal-card").filter(
        has=page.locator(".goal-name", has_text=name)
    )


def test_approve_when_a_motivation_was_typed_then_the_goal_starts_with_it_and_banners_go(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(require_approval=True), tick_rate=10)
    goals = open_page(server.url + "/")
    charts = open_page(server.url + "/charts")
    found = card(goals, "new", "Bake Cake")
    expect(found).to_be_visible(timeout=DISCOVERY_TIMEOUT_MS)
    # Waiting for approval is said on every page, with the goal's name.
    for page in (goals, charts):
        expect(page.locator("#approval-banner")).to_be_visible()
        expect(page.locator("#approval-text")).to_contain_text("Bake Cake")
    charts.screenshot(path=screenshot_dir / "charts-approval-banner.png")

    found.locator(".goal-number").fill("30")
    found.locator(".btn-approve").click()
    current = card(goals, "current", "Bake Cake")
    expect(current.locator(".goal-motivation")).to_have_text("30%")
    goal = server.goal("Bake Cake")
    assert goal is not None
    assert (goal["status"], goal["motivation"]) == ("active", pytest.approx(0.3))
    for page in (goals, charts):
        expect(page.locator("#approval-banner")).to_be_hidden()


def test_goal_command_when_another_tab_changed_the_goal_then_the_newer_value_is_shown(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    """The service answers a stale If-Match with 412 and the current goal (issue 7,
    tests/web/test_goal_lifecycle.py); the answer is played here by the browser, so the
    card's handling is what is tested: it sends the version it shows, and on 412 shows
    the newer goal instead of overwriting it."""
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=5)
    page = open_page(server.url + "/")
    explore = card(page, "current", "Explore")
    expect(explore.locator(".goal-motivation")).to_have_text("50%")
    goal = server.goal("Explore")
    assert goal is not None
    newer = {**goal, "motivation": 0.7, "version": 5}
    seen: list[dict[str, str]] = []

    def stale(route: Route) -> None:
        seen.append(route.request.headers)
        if len(seen) == 1:
            route.fulfill(status=412, content_type="application/json", body=json.dumps(newer))
        else:
            route.fulfill(
                status=200,
                content_type="application/json",
                body=json.dumps({**newer, "motivation": 0.2, "version": 6}),
            )

    page.route(f"**/api/goals/{goal['id']}", stale)
    explore.locator(".goal-number").fill("20")
    explore.locator(".btn-update").click()
    expect(explore.locator(".goal-motivation")).to_have_text("70%")
    expect(explore.locator(".goal-number")).to_have_value("70")
    expect(explore.locator(".goal-notice")).to_contain_text("Changed elsewhere meanwhile")
    expect(explore.locator(".goal-notice")).to_contain_text("instead of your 20%")
    assert seen[0].get("if-match") == f'"{goal["version"]}"'  # the version the card showed
    # Sent again, now with the version the 412 answer gave.
    explore.locator(".goal-number").fill("20")
    explore.locator(".btn-update").click()
    expect(explore.locator(".goal-motivation")).to_have_text("20%")
    assert seen[1].get("if-match") == '"5"'


def test_charts_when_goal_events_arrive_then_the_page_stays_where_it_is_and_lists_them(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=20)
    # The goals learned before the page opened come from the history, at their tick.
    server.wait_for(lambda: server.goal("Bake Cake"), "the kitchen's goal", 60)
    history = server.api("GET", "/api/history/window?last=3000")
    tick = next(
        c["tick"]
        for c in history["goal_changes"]
        if c["goal"] == "Bake Cake" and c["change"] == "discovered"
    )
    page = open_page(server.url + "/charts")
    marker = page.locator("#marker-list li", has_text="Bake Cake discovered")
    expect(marker).to_have_attribute("data-tick", str(tick))
    assert tick in page.evaluate("() => window.dbnCharts.markers().map((m) => m.tick)")
    expect(page.locator("#chart-summary-body tr").first).to_be_visible()
    page.screenshot(path=screenshot_dir / "charts-history-markers.png", full_page=True)

    page.set_viewport_size({"width": 1280, "height": 500})
    goal = server.goal("Explore")
    assert goal is not None
    # Many goal events (a person moving a slider): the list stays bounded, the page still.
    for i in range(220):
        server.api("PATCH", f"/api/goals/{goal['id']}", {"motivation": 0.3 + (i % 50) / 100})
    page.wait_for_function(
        "() => Number(document.getElementById('marker-count').textContent) > 150"
    )
    page.wait_for_timeout(1000)
    assert page.evaluate("() => window.scrollY") == 0
    count = page.locator("#marker-list li").count()
    assert 150 < count <= 200
    clipped = page.evaluate(
        "() => [...document.querySelectorAll('#marker-list li')]"
        ".filter((li) => li.scrollWidth > li.clientWidth).length"
    )
    assert clipped == 0
    first = page.locator("#marker-list li").first.text_content() or ""
    assert first.startswith("tick ")
