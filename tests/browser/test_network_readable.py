"""Browser tests of the readable network page (issue 9, item 5).

Layered layout whose positions stay put across ticks and reloads, labels readable at any
zoom, search, filter by goal, focus on a behaviour's neighbours, executable behaviours
marked, a legend of link directions, tags read and rejected with the true propositions,
and a message instead of a blank page when every goal is done.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import Page, expect

pytestmark = pytest.mark.browser

DISCOVERY_TIMEOUT_MS = 40_000
JUNK_ROOM = "#########\n#RJ.....#\n#.......#\n#.....K.#\n#########\n"
"""A room with a junk object (J, broken tag) beside the robot and the kitchen (K)."""


def positions(page: Page) -> dict[str, list[float]]:
    found: dict[str, list[float]] = page.evaluate(
        "() => Object.fromEntries(window.dbnGraph.nodes().map((n) =>"
        " [n.id(), [n.position().x, n.position().y]]))"
    )
    return found


def pause_when_learned(server: Any) -> None:
    """Pause the run, then step it until the kitchen's goal is learned (still active)."""
    server.api("POST", "/api/runner/pause")
    for _ in range(200):
        if server.goal("Bake Cake") is not None:
            return
        server.api("POST", "/api/runner/step")
    pytest.fail("the kitchen's tag was never read")


def junk_scenario(scenarios: Any) -> dict[str, Any]:
    scenario: dict[str, Any] = scenarios.kitchen(world_map=JUNK_ROOM)
    scenario["world"]["objects"].append(
        {
            "id": "junk",
            "name": "Junk",
            "kind": "junk",
            "marker": "J",
            "portable": False,
            "tag": "{not json",
        }
    )
    return scenario


def test_network_when_the_kitchen_is_learned_then_layered_layout_stays_put_across_ticks_and_reloads(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(junk_scenario(scenarios), tick_rate=10)
    server.api("POST", "/api/runner/pause")
    page = open_page(server.url + "/network")
    page.wait_for_function("() => window.dbnGraph.getElementById('behaviour:Explore').nonempty()")
    page.wait_for_timeout(1000)
    # Ticks change energies and links (the map is being explored), never positions,
    # and never lay the network out again.
    early = positions(page)
    layouts = int(page.evaluate("() => document.body.dataset.layouts"))
    for _ in range(3):
        server.api("POST", "/api/runner/step")
    page.wait_for_timeout(1500)
    if server.goal("Bake Cake") is None:
        assert positions(page) == early
        assert int(page.evaluate("() => document.body.dataset.layouts")) == layouts

    pause_when_learned(server)
    page.wait_for_function("() => window.dbnGraph.getElementById('behaviour:Bake').nonempty()")
    page.wait_for_timeout(1500)  # the last network and link updates are in
    before = positions(page)

    # Layered from the goal: goal left of its achiever, the achiever left of what it needs.
    x = {node: xy[0] for node, xy in before.items()}
    assert x["goal:Bake Cake"] < x["behaviour:Bake"] < x["behaviour:Heat Oven"]
    assert x["behaviour:Bake"] < x["behaviour:Go to Kitchen"]
    assert x["behaviour:Bake"] < x["proposition:Oven On"]

    # A reload draws the same network at the same places.
    page.reload()
    page.wait_for_function("() => window.dbnGraph.getElementById('behaviour:Bake').nonempty()")
    page.wait_for_timeout(500)
    after = positions(page)
    assert {k: after[k] for k in before} == before

    # Executable behaviours (all preconditions true at the last decision) are marked, in
    # the graph and in the node table; the selected one is among them.
    state = set(page.evaluate("() => window.dbnNetwork.truths()"))
    assert "near kitchen" in state or "kitchen found" in state
    known = {b["name"]: b for b in server.api("GET", "/api/behaviours")}
    executable = sorted(
        n
        for n, b in known.items()
        if b["in_network"] and {p.lower() for p in b["preconditions"]} <= state
    )
    assert executable
    shown = page.evaluate(
        "() => window.dbnGraph.nodes('.executable').map((n) => n.data('name')).sort()"
    )
    assert shown == executable
    assert page.locator("#network-selected").text_content() in executable
    row = page.locator("#node-table-body tr").filter(
        has=page.get_by_role("button", name=executable[0], exact=True)
    )
    expect(row.filter(has_text="behaviour")).to_contain_text("executable")

    # The legend says which way each link type points.
    legend = page.locator(".legend-links")
    expect(legend).to_contain_text("predecessor A → B: A needs X (false), B adds X")
    expect(legend).to_contain_text("conflictor A ⊣ B")
    page.screenshot(path=screenshot_dir / "network-layered.png", full_page=True)


@pytest.mark.xfail(
    strict=False,
    raises=PlaywrightError,
    reason="headless Chromium's renderer sometimes crashes ('Target crashed') on the "
    "enlarged label textures when zoomed out: 2 of 4 clean-clone runs before; in issue 9's "
    "third pass it passed alone 3 of 3 times and crashed once in the whole browser run; "
    "the cause is open",
)
def test_network_when_zoomed_out_then_labels_keep_a_readable_size(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=10)
    pause_when_learned(server)
    page = open_page(server.url + "/network")
    page.wait_for_function("() => window.dbnGraph.nodes().length > 3")
    for zoom in (0.5, 1.0, 2.0):  # 0.5 is the page's smallest zoom
        page.evaluate("(z) => window.dbnGraph.zoom(z)", zoom)
        page.wait_for_timeout(200)
        on_screen = page.evaluate(
            "() => parseFloat(window.dbnGraph.nodes()[0].style('font-size'))"
            " * window.dbnGraph.zoom()"
        )
        assert on_screen >= 11.9, (zoom, on_screen)


def test_network_search_filter_and_focus_narrow_the_graph_and_its_table(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=10)
    pause_when_learned(server)
    page = open_page(server.url + "/network")
    page.wait_for_function("() => window.dbnGraph.getElementById('behaviour:Bake').nonempty()")

    page.locator("#node-search").fill("kitchen")
    expect(page.locator("#search-result")).to_contain_text("match")
    matches = page.evaluate("() => window.dbnGraph.nodes('.match').map((n) => n.data('name'))")
    assert matches and all("kitchen" in m.lower() for m in matches)
    assert page.evaluate("() => window.dbnGraph.getElementById('behaviour:Bake').hasClass('faded')")
    expect(page.locator("#node-table-body button", has_text="Heat Oven")).to_be_hidden()
    page.locator("#btn-show-all").click()
    expect(page.locator("#node-search")).to_have_value("")

    # Filter by goal: Explore's part of the network only.
    page.locator("#goal-filter").select_option("Explore")
    hidden = page.evaluate(
        "() => window.dbnGraph.nodes('.filtered').map((n) => n.data('name')).sort()"
    )
    assert "Bake" in hidden and "Explore" not in hidden
    expect(page.locator("#node-table-body button", has_text="Bake").first).to_be_hidden()
    page.locator("#goal-filter").select_option("")

    # Focus on a behaviour chosen by keyboard in the node table.
    button = page.locator("#node-table-body button", has_text="Heat Oven")
    button.focus()
    page.keyboard.press("Enter")
    expect(page.locator("#details-name")).to_have_text("Heat Oven")
    page.locator("#btn-focus").click()
    expect(page.locator("#btn-focus")).to_have_attribute("aria-pressed", "true")
    faded = page.evaluate(
        "() => { const n = window.dbnGraph.getElementById('behaviour:Heat Oven');"
        " const near = n.closedNeighborhood().nodes().map((m) => m.id());"
        " const far = window.dbnGraph.nodes().filter((m) => !near.includes(m.id()));"
        " return [near.every((id) => !window.dbnGraph.getElementById(id).hasClass('faded')),"
        " far.length > 0 && far.every((m) => m.hasClass('faded'))]; }"
    )
    assert faded == [True, True]
    page.screenshot(path=screenshot_dir / "network-focus.png", full_page=True)


def test_network_panel_shows_tags_read_and_rejected_and_the_true_propositions(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(junk_scenario(scenarios), tick_rate=10)
    page = open_page(server.url + "/network")
    rejected = page.locator("#tag-list li.tag-rejected")
    expect(rejected).to_contain_text("junk", timeout=DISCOVERY_TIMEOUT_MS)
    tags = server.api("GET", "/api/tags")
    junk = next(t for t in tags if t["object"] == "junk")
    expect(rejected.locator(".tag-reason")).to_have_text(f"Reason: {junk['reason']}")
    read = page.locator("#tag-list li.tag-accepted").filter(has_text="kitchen")
    expect(read).to_be_visible(timeout=DISCOVERY_TIMEOUT_MS)
    read.locator("summary").click()
    expect(read.locator("pre")).to_contain_text('"Bake Cake"')
    assert page.locator("#tag-list pre").count() >= 2  # raw text, never parsed as HTML
    server.api("POST", "/api/runner/pause")
    page.wait_for_timeout(1500)
    state = sorted(server.api("GET", "/api/state"))
    expect(page.locator("#proposition-list li")).to_have_count(len(state))
    for name in state:
        expect(page.locator("#proposition-list")).to_contain_text(name)


def test_network_when_every_goal_is_done_then_the_page_says_so(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=40)
    server.wait_for(
        lambda: (
            all(g["status"] == "completed" for g in server.api("GET", "/api/goals"))
            and len(server.api("GET", "/api/goals")) == 2
        ),
        "every goal completed",
        60,
    )
    page = open_page(server.url + "/network")
    message = page.locator("#network-empty")
    expect(message).to_be_visible()
    expect(message).to_contain_text("Every goal is done (2 completed)")
    page.screenshot(path=screenshot_dir / "network-all-done.png")
