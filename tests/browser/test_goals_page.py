"""Browser tests of the goals page (figures 3-6, 5-9, 5-10) in headless Chromium.

The robot finds the kitchen, whose tag teaches the goal `Bake Cake`; a person approves
it, lowers its motivation in one browser and sees the change in a second browser and in
the charts; the goal is completed and restarted. Tag text with markup shows as text.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

pytestmark = pytest.mark.browser

SCRIPT_GOAL = "<script>alert(1)</script>"
IMG_BEHAVIOUR = '<img src=x onerror="alert(2)">'
DISCOVERY_TIMEOUT_MS = 30_000


def card(page: Page, column: str, name: str) -> Any:
    """The goal card called `name` in the column `column` (current, new, failed,
    cancelled, completed)."""
    return page.locator(f"#{column}-goals .goal-card").filter(
        has=page.locator(".goal-name", has_text=name)
    )


def test_goals_page_when_bake_cake_is_found_then_motivation_changes_reach_every_page(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(require_approval=True), tick_rate=10)
    first = open_page(server.url + "/")
    second = open_page(server.url + "/")
    charts = open_page(server.url + "/charts")
    expect(first.locator("#live-status")).to_have_attribute("data-state", "open")
    expect(first.locator("#client-count")).to_have_text("3")
    expect(second.locator("#client-count")).to_have_text("3")

    # The tag is read: the new goal waits for approval in both browsers (figure 3-6).
    found = card(first, "new", "Bake Cake")
    expect(found).to_be_visible(timeout=DISCOVERY_TIMEOUT_MS)
    expect(found.locator(".goal-status")).to_have_text("waiting for approval")
    expect(card(second, "new", "Bake Cake")).to_be_visible()
    first.locator("#btn-pause").click()
    expect(first.locator("#runner-state")).to_have_text("paused")
    expect(second.locator("#runner-state")).to_have_text("paused")

    found.locator(".btn-approve").click()
    current = card(first, "current", "Bake Cake")
    expect(current.locator(".goal-motivation")).to_have_text("100%")
    expect(card(second, "current", "Bake Cake").locator(".goal-motivation")).to_have_text("100%")
    expect(first.locator('[data-count="new"]')).to_have_text("0")
    expect(card(second, "new", "Bake Cake")).to_have_count(0)

    # Lower the motivation in the first browser (figure 5-10).
    current.locator(".goal-number").fill("10")
    current.locator(".btn-update").click()
    expect(current.locator(".goal-motivation")).to_have_text("10%")
    other = card(second, "current", "Bake Cake")
    expect(other.locator(".goal-motivation")).to_have_text("10%")
    expect(other.locator(".goal-slider")).to_have_value("10")
    goal = server.goal("Bake Cake")
    assert goal is not None
    assert goal["motivation"] == pytest.approx(0.1)
    first.screenshot(path=screenshot_dir / "goals-motivation-lowered.png", full_page=True)

    # The charts mark the tick of the change (figure 5-11); the runner is paused there.
    tick = server.api("GET", "/api/runner")["tick"]
    marker = charts.locator("#marker-list li", has_text="Bake Cake changed (motivation 10%)")
    expect(marker).to_have_count(1)
    expect(marker).to_have_attribute("data-tick", str(tick))
    drawn = charts.evaluate("() => window.dbnCharts.markers().map((m) => m.tick)")
    assert tick in drawn

    # Resume: the robot explores, then bakes; the goal moves to Completed in both browsers.
    first.locator("#btn-resume").click()
    done = card(first, "completed", "Bake Cake")
    expect(done).to_be_visible(timeout=DISCOVERY_TIMEOUT_MS)
    expect(card(second, "completed", "Bake Cake")).to_be_visible()
    expect(done.locator(".btn-restart")).to_be_visible()
    expect(done.locator(".btn-cancel")).to_be_hidden()
    expect(charts.locator("#marker-list li", has_text="Bake Cake completed")).to_have_count(1)
    # The goal's behaviours took part from the change on (a new goal's behaviours wait).
    first_ticks = charts.evaluate("() => window.dbnCharts.firstTicks()")
    assert {"Explore", "Go to Kitchen", "Heat Oven", "Bake"} <= set(first_ticks)
    assert all(first_ticks[name] > tick for name in ("Go to Kitchen", "Heat Oven", "Bake"))
    first.locator("#btn-pause").click()
    expect(first.locator("#runner-state")).to_have_text("paused")
    first.screenshot(path=screenshot_dir / "goals-completed.png", full_page=True)
    charts.screenshot(path=screenshot_dir / "charts.png", full_page=True)

    # Restart it (§5.1.3): back among the current goals, everywhere.
    done.locator(".btn-restart").click()
    expect(card(first, "current", "Bake Cake")).to_be_visible()
    expect(card(second, "current", "Bake Cake")).to_be_visible()
    expect(card(second, "completed", "Bake Cake")).to_have_count(0)
    restarted = server.goal("Bake Cake")
    assert restarted is not None
    assert restarted["status"] == "active"
    expect(charts.locator("#marker-list li", has_text="Bake Cake restarted")).to_have_count(1)


def test_goals_page_when_a_goal_is_cancelled_then_it_waits_in_its_section_until_brought_back(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=20)
    page = open_page(server.url + "/")
    explore = card(page, "current", "Explore")
    expect(explore.locator(".goal-motivation")).to_have_text("50%")
    page.locator("#btn-pause").click()
    expect(page.locator("#runner-state")).to_have_text("paused", timeout=15_000)

    explore.locator(".btn-cancel").click()
    cancelled = card(page, "cancelled", "Explore")
    expect(cancelled.locator(".goal-status")).to_have_text("cancelled")
    expect(card(page, "current", "Explore")).to_have_count(0)
    expect(page.locator('[data-count="cancelled"]')).to_have_text("1")
    expect(card(page, "new", "Explore")).to_have_count(0)
    expect(cancelled.locator(".btn-update")).to_be_hidden()

    # "Bring back" needs a motivation above 0; then the goal is active again (§3.5).
    cancelled.locator(".goal-number").fill("0")
    cancelled.locator(".btn-bring-back").click()
    expect(cancelled.locator(".goal-error")).to_contain_text("above 0")
    cancelled.locator(".goal-number").fill("35")
    cancelled.locator(".btn-bring-back").click()
    back = card(page, "current", "Explore")
    expect(back.locator(".goal-motivation")).to_have_text("35%")
    goal = server.goal("Explore")
    assert goal is not None
    assert (goal["status"], goal["motivation"]) == ("active", pytest.approx(0.35))


def test_goals_page_when_motivation_is_out_of_range_then_the_card_says_why(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=5)
    page = open_page(server.url + "/")
    explore = card(page, "current", "Explore")
    explore.locator(".goal-number").fill("150")
    explore.locator(".btn-update").click()
    expect(explore.locator(".goal-error")).to_contain_text("motivation")
    expect(explore.locator(".goal-motivation")).to_have_text("50%")
    goal = server.goal("Explore")
    assert goal is not None
    assert goal["motivation"] == pytest.approx(0.5)


def test_pages_when_a_tag_names_things_with_markup_then_they_show_as_text(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    extra = {
        "name": IMG_BEHAVIOUR,
        "preconditions": ["Near Kitchen", "Oven On"],
        "add": ["Cake Baked"],
        "delete": [],
        "action": None,
    }
    tag = scenarios.kitchen_tag(goal=SCRIPT_GOAL, extra=[extra])
    scenario = scenarios.kitchen(world_map=scenarios.HALL, require_approval=True, tag=tag)
    server = live_server(scenario, tick_rate=20)
    goals = open_page(server.url + "/")
    name = card(goals, "new", SCRIPT_GOAL).locator(".goal-name")
    expect(name).to_have_text(SCRIPT_GOAL, timeout=DISCOVERY_TIMEOUT_MS)
    assert name.text_content() == SCRIPT_GOAL
    # Hold the run still with the goal's behaviours in the network: approve, one tick.
    server.api("POST", "/api/runner/pause")
    goal = server.goal(SCRIPT_GOAL)
    assert goal is not None
    server.api("POST", f"/api/goals/{goal['id']}/approve")
    server.api("POST", "/api/runner/step")
    name = card(goals, "current", SCRIPT_GOAL).locator(".goal-name")
    expect(name).to_have_text(SCRIPT_GOAL)
    assert goals.locator("main img").count() == 0
    scripts = goals.evaluate("() => [...document.scripts].map((s) => s.textContent).join('')")
    assert "alert" not in scripts

    network = open_page(server.url + "/network")
    network.wait_for_function(
        "(name) => window.dbnGraph"
        " && window.dbnGraph.getElementById('behaviour:' + name).nonempty()",
        arg=IMG_BEHAVIOUR,
    )
    box = network.locator("#graph").bounding_box()
    assert box is not None
    x, y = network.evaluate(
        "(name) => { const p = window.dbnGraph.getElementById('behaviour:' + name)"
        ".renderedPosition(); return [p.x, p.y]; }",
        IMG_BEHAVIOUR,
    )
    network.mouse.click(box["x"] + x, box["y"] + y)
    expect(network.locator("#details-name")).to_have_text(IMG_BEHAVIOUR)
    expect(network.locator("#details-pre")).to_contain_text("Oven On")
    assert network.locator("main img").count() == 0
    network.screenshot(path=screenshot_dir / "network-markup-names.png")

    charts = open_page(server.url + "/charts")
    expect(charts.locator("#marker-list")).to_contain_text(f"{SCRIPT_GOAL} discovered")
    assert charts.locator("main img, main script").count() == 0


def test_goals_page_when_a_goal_really_fails_then_its_reason_shows_and_retry_makes_it_active(
    live_server: Any, open_page: Any, screenshot_dir: Path
) -> None:
    """office-impossible, seed 0: Print Report can never be done, fails (issue 7 item 3),
    and the page shows it under Failed goals with the service's reason; Retry restarts it."""
    server = live_server("office-impossible", tick_rate=100)
    failed = server.wait_for(
        lambda: (g := server.goal("Print Report")) and g["status"] == "failed" and g,
        "Print Report failed",
        60,
    )
    server.api("POST", "/api/runner/pause")
    page = open_page(server.url + "/")
    failed_card = card(page, "failed", "Print Report")
    expect(failed_card).to_be_visible()
    assert failed["reason"]
    expect(failed_card.locator(".goal-reason")).to_have_text(f"Reason: {failed['reason']}")
    page.screenshot(path=str(screenshot_dir / "goals-failed.png"), full_page=True)
    failed_card.locator(".btn-retry").click()
    expect(card(page, "current", "Print Report")).to_be_visible()
    retried = server.goal("Print Report")
    assert retried is not None and retried["status"] == "active"
    assert retried["version"] > failed["version"]
