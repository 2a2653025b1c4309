"""Browser tests of time travel (issue 9, items 1, 2 and 9): the tick scrubber shared by
every page, step back and forth, a click on a chart, "Live", the decision inspector's
numbers against GET /api/ticks/{tick}, and the diff between two ticks; axe and 375 px
with a past tick shown; screenshots of each page with the scrubber and of the inspector.

All against a real `dbn serve` and its real API (no mocked route)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

from tests.browser.test_accessibility import axe_violations

pytestmark = pytest.mark.browser

SLOW_MS = 40_000  # a first layout or a history load on a loaded 2-core machine
PAGES = {"goals": "/", "network": "/network", "map": "/map", "charts": "/charts"}


def runner_tick(server: Any) -> int:
    return int(server.api("GET", "/api/runner")["tick"])


def first_tick(server: Any) -> int:
    return int(server.api("GET", "/api/history?limit=1")[0]["tick"])


def tick_record(server: Any, tick: int) -> dict[str, Any]:
    record: dict[str, Any] = server.api("GET", f"/api/ticks/{tick}")
    return record


def kitchen_learned(server: Any, scenarios: Any, tick_rate: float = 10) -> Any:
    """A running service whose robot has found the kitchen and learned to bake."""
    server = server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=tick_rate)
    server.wait_for(lambda: server.goal("Bake Cake"), "the kitchen's goal", 90)
    server.wait_for(lambda: runner_tick(server) >= 20, "20 ticks", 60)
    return server


def richest_tick(server: Any) -> int:
    """The first stored tick with the most behaviours in its decision."""
    best, most = first_tick(server), -1
    for tick in range(first_tick(server), runner_tick(server) - 1):
        count = len(tick_record(server, tick)["behaviours"])
        if count > most:
            best, most = tick, count
    return best


def shown(page: Page, tick: int) -> None:
    """Wait until every follower of the timeline has drawn `tick`'s record."""
    expect(page.locator("body")).to_have_attribute("data-shown-tick", str(tick), timeout=SLOW_MS)


def view_tick(page: Page) -> int:
    expect(page.locator("body")).to_have_attribute("data-view-tick", re.compile(r"^\d+$"))
    return int(page.locator("body").get_attribute("data-view-tick") or "")


def graph_energies(page: Page) -> dict[str, float]:
    pairs = page.evaluate(
        "() => window.dbnGraph.nodes('[kind = \"behaviour\"]')"
        ".map((n) => [n.data('name'), n.data('energy')])"
    )
    return {name: energy for name, energy in pairs}


def test_scrubber_when_stepped_back_then_every_page_draws_that_tick_until_live(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = kitchen_learned(live_server, scenarios)
    page = open_page(server.url + "/network")
    expect(page.locator("#live-status")).to_have_attribute("data-state", "open")
    expect(page.locator("#node-table-body")).to_contain_text("Explore", timeout=SLOW_MS)
    expect(page.locator("#past-banner")).to_be_hidden()
    expect(page.locator("#tl-live")).to_have_attribute("aria-pressed", "true")

    page.locator("#tl-back").click()
    back = view_tick(page)
    assert back < runner_tick(server)
    shown(page, back)
    # The robot bakes quickly and then has nothing left to do (an empty network): go to
    # just after the tick with the most behaviours, then step back onto it.
    tick = richest_tick(server)
    page.get_by_label("Go to tick").fill(str(tick + 1))
    page.get_by_role("button", name="Go", exact=True).click()
    shown(page, tick + 1)
    page.locator("#tl-back").click()
    shown(page, tick)
    record = tick_record(server, tick)
    banner = page.locator("#past-banner")
    expect(banner).to_be_visible()
    expect(banner).to_contain_text(f"Viewing tick {tick}")
    expect(banner.get_by_role("button", name="Live")).to_be_visible()
    assert re.search(rf"[?&]tick={tick}\b", page.url)
    expect(page.locator("#network-selected")).to_have_text(record["selected"] or "none")
    in_graph = graph_energies(page)
    expected = {b["name"]: b["energy"] for b in record["behaviours"] if b["name"] in in_graph}
    assert expected and {n: in_graph[n] for n in expected} == expected

    # The run moves on; the page keeps the past tick.
    server.wait_for(lambda: runner_tick(server) >= tick + 10, "ten more ticks", 60)
    expect(page.locator("body")).to_have_attribute("data-tick", str(tick))
    expect(page.locator("#network-selected")).to_have_text(record["selected"] or "none")
    page.screenshot(path=screenshot_dir / "timeline-network.png", full_page=True)

    # The tick is kept across pages: by the navigation links' ?tick=N ...
    page.locator(".site-nav a[data-nav='map']").click()
    page.wait_for_url(re.compile(rf"/map\?tick={tick}$"))
    shown(page, tick)
    expect(page.locator("#past-banner")).to_contain_text(f"Viewing tick {tick}")
    robot = record["world"]["robot"]
    expect(page.locator("#robot-position")).to_have_text(f"({robot[0]}, {robot[1]})")
    expect(page.locator("#map-selected")).to_have_text(record["selected"] or "none")
    page.screenshot(path=screenshot_dir / "timeline-map.png", full_page=True)

    page.locator(".site-nav a[data-nav='goals']").click()
    page.wait_for_url(re.compile(rf"/\?tick={tick}$"))
    shown(page, tick)
    cards = page.locator(".goal-card")
    expect(cards).to_have_count(len(record["goals"]))
    statuses = {
        card.get_attribute("data-goal-name"): card.get_attribute("data-status")
        for card in cards.all()
    }
    assert statuses == {g["name"]: g["status"] for g in record["goals"]}
    # Goals can only be changed live.
    expect(page.locator(".goal-card button:visible").first).to_be_disabled()
    page.screenshot(path=screenshot_dir / "timeline-goals.png", full_page=True)

    # ... and by the tab's sessionStorage when a page is opened without the query.
    page.goto(server.url + "/charts")
    shown(page, tick)
    expect(page.locator("#past-banner")).to_contain_text(f"Viewing tick {tick}")
    expect(page.locator("#insp-tick")).to_have_text(str(tick), timeout=SLOW_MS)
    page.screenshot(path=screenshot_dir / "timeline-charts.png", full_page=True)

    # "Live" returns every page to the stream.
    page.locator(".site-nav a[data-nav='network']").click()
    shown(page, tick)
    page.locator("#past-banner").get_by_role("button", name="Live").click()
    expect(page.locator("#past-banner")).to_be_hidden()
    expect(page.locator("body")).to_have_attribute("data-view-tick", "")
    assert "tick=" not in page.url
    page.wait_for_function(
        "(t) => Number(document.body.dataset.tick) > t", arg=tick + 10, timeout=SLOW_MS
    )
    expect(page.locator("#tl-live")).to_have_attribute("aria-pressed", "true")
    page.goto(server.url + "/map")
    expect(page.locator("#past-banner")).to_be_hidden()


def test_scrubber_when_stepped_by_buttons_and_keys_then_the_tick_moves_by_one(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = kitchen_learned(live_server, scenarios)
    server.api("POST", "/api/runner/pause")
    latest = runner_tick(server)
    page = open_page(server.url + "/map")
    expect(page.locator("#live-status")).to_have_attribute("data-state", "open")
    slider = page.get_by_role("slider", name="Time")
    expect(slider).to_have_attribute("max", str(latest))
    expect(slider).to_have_attribute("min", str(first_tick(server)))

    page.get_by_role("button", name="Step back one tick").click()
    shown(page, latest - 1)
    page.get_by_role("button", name="Step back one tick").click()
    shown(page, latest - 2)
    expect(slider).to_have_attribute("aria-valuetext", f"tick {latest - 2} of {latest}")
    page.get_by_role("button", name="Step forward one tick").click()
    shown(page, latest - 1)

    slider.focus()
    page.keyboard.press("ArrowLeft")
    shown(page, latest - 2)
    page.keyboard.press("Home")
    shown(page, first_tick(server))
    robot = tick_record(server, first_tick(server))["world"]["robot"]
    expect(page.locator("#robot-position")).to_have_text(f"({robot[0]}, {robot[1]})")

    page.get_by_label("Go to tick").fill(str(latest - 5))
    page.get_by_role("button", name="Go", exact=True).click()
    shown(page, latest - 5)

    # Play steps forward one tick at a time and returns to live at the latest tick.
    page.get_by_role("button", name="Play").click()
    expect(page.locator("#past-banner")).to_be_hidden(timeout=SLOW_MS)
    expect(page.locator("#tl-live")).to_have_attribute("aria-pressed", "true")


def test_chart_when_clicked_at_a_tick_then_every_view_shows_that_tick(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = kitchen_learned(live_server, scenarios)
    server.api("POST", "/api/runner/pause")
    latest = runner_tick(server)
    page = open_page(server.url + "/charts")
    expect(page.locator("body")).to_have_attribute("data-history-loaded", "true", timeout=SLOW_MS)
    expect(page.locator("body")).to_have_attribute("data-last-tick", str(latest), timeout=SLOW_MS)
    target = (first_tick(server) + latest) // 2
    x, y = page.evaluate(
        """(t) => {
            const u = window.dbnCharts.charts().energy;
            const r = u.over.getBoundingClientRect();
            return [r.left + u.valToPos(t, 'x'), r.top + r.height / 2];
        }""",
        target,
    )
    page.mouse.click(x, y)
    shown(page, target)
    expect(page.locator("#past-banner")).to_contain_text(f"Viewing tick {target}")
    expect(page.locator("#insp-tick")).to_have_text(str(target))
    record = tick_record(server, target)
    expect(page.locator("#insp-selected")).to_have_text(record["selected"] or "none")
    page.locator("#inspector").scroll_into_view_if_needed()
    page.screenshot(path=screenshot_dir / "timeline-chart-jump.png", full_page=True)

    # A goal event in the list jumps there by keyboard too.
    jump = page.locator("#marker-list li button").first
    event_tick = int(jump.inner_text().split()[1])
    jump.focus()
    page.keyboard.press("Enter")
    shown(page, event_tick)


def fmt(value: float) -> str:
    """`formatEnergy` of static/js/live.js."""
    if value == 0:
        return "0.00"
    if abs(value) < 0.01 or abs(value) >= 10000:
        mantissa, exponent = f"{value:.2e}".split("e")
        return f"{mantissa}e{'+' if int(exponent) >= 0 else '-'}{abs(int(exponent))}"
    return f"{value:.2f}"


def test_inspector_when_a_tick_is_shown_then_its_numbers_are_the_apis(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = kitchen_learned(live_server, scenarios)
    server.api("POST", "/api/runner/pause")
    # The latest tick with a selection and at least two behaviours.
    tick = runner_tick(server)
    record = tick_record(server, tick)
    start = first_tick(server)
    while tick > start and (record["selected"] is None or len(record["behaviours"]) < 2):
        tick -= 1
        record = tick_record(server, tick)
    assert record["selected"] is not None and len(record["behaviours"]) >= 2

    page = open_page(server.url + f"/network?tick={tick}")
    shown(page, tick)
    inspector = page.locator("#inspector")
    expect(inspector).to_have_attribute("data-tick", str(tick))
    expect(page.locator("#insp-tick")).to_have_text(str(tick))
    expect(page.locator("#insp-selected")).to_have_text(record["selected"])
    expect(page.locator("#insp-runner-up")).to_have_text(record["runner_up"] or "none")
    if isinstance(record["margin"], int | float):
        expect(page.locator("#insp-margin")).to_have_text(fmt(record["margin"]))
    expect(page.locator("#insp-threshold")).to_have_text(fmt(record["threshold"]))
    expect(page.locator("#insp-iterations")).to_have_text(str(record["iterations"]))
    reason = page.locator("#insp-reason").inner_text()
    assert reason.startswith(f"{record['selected']} won"), reason
    selected = next(b for b in record["behaviours"] if b["name"] == record["selected"])
    assert fmt(selected["energy"]) in reason
    if record["runner_up"]:
        assert record["runner_up"] in reason

    rows = page.locator("#insp-body tr")
    expect(rows).to_have_count(len(record["behaviours"]))
    for behaviour in record["behaviours"]:
        row = page.locator(f"#insp-body tr[data-behaviour='{behaviour['name']}']")
        values = row.evaluate(
            """(tr) => Object.fromEntries([...tr.querySelectorAll('[data-value]')]
                .map((td) => [td.dataset.field || 'part:' + td.dataset.part,
                              Number(td.dataset.value)]))"""
        )
        assert values["energy"] == behaviour["energy"]
        assert values["bonus"] == behaviour["bonus"]
        for part, amount in behaviour["parts"].items():
            assert values[f"part:{part}"] == amount, (behaviour["name"], part)
        assert values["sum"] == pytest.approx(behaviour["energy"], abs=1e-9)
        executable = row.locator("[data-field='executable']")
        expect(executable).to_have_text("yes" if behaviour["executable"] else "no")
        expect(row.locator("[data-field='energy']")).to_have_text(fmt(behaviour["energy"]))
    expect(page.locator("#insp-body tr.winner")).to_have_attribute(
        "data-behaviour", record["selected"]
    )

    page.locator("#insp-iter-details summary").click()
    expect(page.locator("#insp-iter-hint")).to_contain_text("iterations", timeout=SLOW_MS)
    inspector.scroll_into_view_if_needed()
    inspector.screenshot(path=screenshot_dir / "inspector.png")


def test_diff_when_two_ticks_are_compared_then_links_goals_and_selection_changes_are_listed(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = kitchen_learned(live_server, scenarios)
    server.api("POST", "/api/runner/pause")

    def key(link: dict[str, Any]) -> str:
        return f"{link['type']}|{link['source']}|{link['target']}|{link.get('proposition') or ''}"

    def goal_names(record: dict[str, Any]) -> set[str]:
        return {g["name"] for g in record["goals"]}

    # A: the first tick (only Explore); B: the first tick that knows the kitchen's goal
    # and has links A lacks.
    a = first_tick(server)
    ra = tick_record(server, a)
    links_at_a = {key(link) for link in ra["network"]["links"]}
    b = a
    rb = ra
    for tick in range(a + 1, runner_tick(server) + 1):
        rb = tick_record(server, tick)
        links = {key(link) for link in rb["network"]["links"]}
        if "Bake Cake" in goal_names(rb) and links - links_at_a:
            b = tick
            break
    assert b > a, "no stored tick knows the kitchen's goal with new links"
    assert goal_names(ra) == {"Explore"}

    def text(link: dict[str, Any]) -> str:
        via = f" (via {link['proposition']})" if link.get("proposition") else ""
        return f"{link['type']}: {link['source']} → {link['target']}{via}"

    links_a = {key(link): link for link in ra["network"]["links"]}
    links_b = {key(link): link for link in rb["network"]["links"]}
    gained = [text(links_b[k]) for k in sorted(set(links_b) - set(links_a))]
    lost = [text(links_a[k]) for k in sorted(set(links_a) - set(links_b))]
    assert gained, "the kitchen's behaviours bring links"

    page = open_page(server.url + "/network")
    expect(page.locator("#live-status")).to_have_attribute("data-state", "open")
    page.get_by_label("Tick A").fill(str(a))
    page.get_by_label("Tick B").fill(str(b))
    page.get_by_role("button", name="Compare").click()
    result = page.locator("#diff-result")
    expect(result).to_be_visible(timeout=SLOW_MS)
    expect(result).to_have_attribute("data-b", str(b))
    assert page.locator("#diff-gained li").all_inner_texts() == gained
    assert page.locator("#diff-lost li").all_inner_texts() == (lost or ["none"])
    expect(page.locator("#diff-goals")).to_contain_text("Bake Cake: added")
    if ra["selected"] != rb["selected"]:
        expected = f"selection changed: {ra['selected'] or 'none'} → {rb['selected'] or 'none'}"
    else:
        expected = f"selection unchanged ({rb['selected'] or 'none'})"
    expect(page.locator("#diff-message")).to_contain_text(expected)
    expect(page.locator("#diff-message")).to_contain_text(f"{len(gained)} links gained")
    page.locator("#tick-diff").screenshot(path=screenshot_dir / "tick-diff.png")


@pytest.mark.parametrize("width", [1280, 375])
def test_every_page_in_the_past_when_checked_by_axe_then_no_violation_and_no_sideways_scroll(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path, width: int
) -> None:
    server = kitchen_learned(live_server, scenarios)
    tick = runner_tick(server) - 5
    for name, path in PAGES.items():
        page = open_page(server.url + f"{path}?tick={tick}")
        page.set_viewport_size({"width": width, "height": 800})
        expect(page.locator("#live-status")).to_have_attribute("data-state", "open")
        shown(page, tick)
        if name in ("network", "charts"):
            expect(page.locator("#insp-tick")).to_have_text(str(tick), timeout=SLOW_MS)
        assert axe_violations(page) == [], name
        scroll_width = page.evaluate("() => document.scrollingElement.scrollWidth")
        assert scroll_width <= width, (name, scroll_width)
        if width == 375:
            page.screenshot(path=screenshot_dir / f"timeline-{name}-375.png", full_page=True)


def test_inspector_when_a_sub_network_decided_then_its_levels_are_listed(
    live_server: Any, open_page: Any, screenshot_dir: Path
) -> None:
    """Hierarchical networks: at a tick where a high-level behaviour ran its sub-network,
    the inspector lists each level's selection and energies, and the acting behaviour."""
    server = live_server("breakfast", tick_rate=20)

    def nested_tick() -> int | None:
        last = runner_tick(server)
        for tick in range(max(first_tick(server), last - 30), last + 1):
            if tick_record(server, tick)["subnetworks"]:
                return tick
        return None

    server.wait_for(nested_tick, "a tick decided inside a sub-network", 120)
    server.api("POST", "/api/runner/pause")
    tick = nested_tick()
    assert tick is not None
    record = tick_record(server, tick)
    page = open_page(server.url + f"/network?tick={tick}")
    shown(page, tick)
    levels = page.locator("#insp-levels")
    expect(levels).to_be_visible()
    expect(page.locator("#insp-executed")).to_have_text(record["executed"] or "none")
    items = page.locator("#insp-level-list > li")
    expect(items).to_have_count(len(record["subnetworks"]))
    first = record["subnetworks"][0]
    expect(items.first).to_contain_text(f"selected {first['selected'] or 'none'}")
    for name in first["energies"]:
        expect(items.first).to_contain_text(name)
    levels.screenshot(path=str(screenshot_dir / "inspector-subnetworks.png"))
    # A tick without a sub-network hides the section.
    plain = next(
        t
        for t in range(first_tick(server), runner_tick(server) + 1)
        if not tick_record(server, t)["subnetworks"]
    )
    page.goto(server.url + f"/network?tick={plain}")
    shown(page, plain)
    expect(levels).to_be_hidden()


def test_inspector_when_the_guard_kept_a_dead_end_out_then_it_says_which_and_why(
    live_server: Any, open_page: Any
) -> None:
    """The one-hand tea world, seed 0: from tick 137 the guard keeps Pick up Milk out
    (`app.agent.traps`); the inspector names it and the goal it would strand, and says
    nothing of the kind for an earlier tick."""
    world = Path(__file__).resolve().parents[1] / "worlds" / "tea-milk-last.json"
    server = live_server(str(world), tick_rate=50)
    server.wait_for(lambda: runner_tick(server) >= 145, "145 ticks", 90)
    server.api("POST", "/api/runner/pause")
    assert tick_record(server, 140)["avoided"], "the guard vetoed nothing at tick 140"
    page = open_page(server.url + "/network?tick=140")
    shown(page, 140)
    avoided = page.locator("#insp-avoided")
    expect(avoided).to_be_visible()
    expect(avoided).to_contain_text("Pick up Milk")
    expect(avoided).to_contain_text("Make Tea unreachable")
    page.goto(server.url + "/network?tick=100")
    shown(page, 100)
    expect(avoided).to_be_hidden()
