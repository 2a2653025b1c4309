"""Browser tests of the behaviour-net, map and charts pages and the runner controls.

One test runs the thesis' scenario `dbn-cake` (§5.1.3) until the robot discovers
`Bake Cake` and screenshots every page; the others use the small kitchen scenario of
`conftest.py` and check that each view draws what the service reports and follows it.
"""

from __future__ import annotations

import re
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

pytestmark = pytest.mark.browser

DISCOVERY_TIMEOUT_MS = 40_000
ROBOT_RGB = (47, 111, 222)
PATH_RGB = (39, 174, 96)
WALL_RGB = (28, 28, 28)
UNEXPLORED_RGB = (59, 67, 80)


def body_number(page: Page, key: str) -> int:
    value = page.evaluate(f"() => document.body.dataset.{key}")
    return int(value) if value else -1


def wait_body_above(page: Page, key: str, value: int) -> None:
    page.wait_for_function(
        f"(v) => Number(document.body.dataset.{key} || -1) > v", arg=value, timeout=20_000
    )


def to_fixed_2(value: float) -> str:
    """`value.toFixed(2)` as JavaScript writes it (halves of the exact value go up)."""
    return str(Decimal(value).quantize(Decimal("0.01"), rounding=ROUND_HALF_UP))


def graph_names(page: Page, selector: str) -> list[str]:
    names: list[str] = page.evaluate(
        "(s) => window.dbnGraph.nodes(s).map((n) => n.data('name')).sort()", selector
    )
    return names


def click_node(page: Page, node_id: str) -> None:
    """Click a cytoscape node where it is drawn."""
    page.wait_for_function("(id) => window.dbnGraph.getElementById(id).nonempty()", arg=node_id)
    box = page.locator("#graph").bounding_box()
    assert box is not None
    x, y = page.evaluate(
        "(id) => { const p = window.dbnGraph.getElementById(id).renderedPosition();"
        " return [p.x, p.y]; }",
        node_id,
    )
    page.mouse.click(box["x"] + x, box["y"] + y)


def canvas_pixel(page: Page, cell: list[int], cells_wide: int) -> tuple[int, int, int]:
    """The colour at the centre of a map cell on the canvas."""
    rgb: list[int] = page.evaluate(
        """([x, y, wide]) => {
            const canvas = document.getElementById('map-canvas');
            const size = canvas.width / wide;
            const at = (v) => Math.floor((v + 0.5) * size);
            const data = canvas.getContext('2d').getImageData(at(x), at(y), 1, 1).data;
            return [data[0], data[1], data[2]];
        }""",
        [cell[0], cell[1], cells_wide],
    )
    return rgb[0], rgb[1], rgb[2]


def test_gui_when_dbn_cake_runs_then_bake_cake_is_discovered_and_every_page_shows_it(
    live_server: Any, open_page: Any, screenshot_dir: Path
) -> None:
    server = live_server("dbn-cake", tick_rate=40)
    goals = open_page(server.url + "/")
    expect(goals.locator("#current-goals .goal-name", has_text="Explore")).to_be_visible()
    bake = goals.locator(".goal-card").filter(has=goals.locator(".goal-name", has_text="Bake Cake"))
    expect(bake).to_be_visible(timeout=DISCOVERY_TIMEOUT_MS)
    goals.locator("#btn-pause").click()
    expect(goals.locator("#runner-state")).to_have_text("paused")
    goals.screenshot(path=screenshot_dir / "goals.png", full_page=True)

    network = open_page(server.url + "/network")
    network.wait_for_function("() => window.dbnGraph && window.dbnGraph.nodes().length > 0")
    goal_nodes = graph_names(network, '[kind = "goal"]')
    assert "Bake Cake" in goal_nodes
    behaviours = {b["name"] for b in server.api("GET", "/api/behaviours") if b["in_network"]}
    assert set(graph_names(network, '[kind = "behaviour"]')) == behaviours
    network.screenshot(path=screenshot_dir / "network.png")

    map_page = open_page(server.url + "/map")
    expect(map_page.locator("#object-list")).to_contain_text("Kitchen")
    map_page.screenshot(path=screenshot_dir / "map.png")

    charts = open_page(server.url + "/charts")
    expect(charts.locator("#marker-list")).to_contain_text("Bake Cake discovered")
    tick = server.api("GET", "/api/runner")["tick"]
    expect(charts.locator("#chart-ticks")).to_have_text(str(tick))
    charts.screenshot(path=screenshot_dir / "charts-dbn-cake.png", full_page=True)


def test_network_page_when_the_robot_learns_then_the_graph_grows_and_follows_each_tick(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    # The run starts paused and is stepped through the API, so each state the page must
    # show is held until it does: in the hall the robot reads the kitchen's tag at tick 15
    # and bakes by tick 17, when Go to Kitchen leaves the network again (a page that
    # waited on wall time could look after that).
    server = live_server(
        scenarios.kitchen(world_map=scenarios.HALL),
        tick_rate=10,
        env={"DBN_START_RUNNING": "false"},
    )
    assert [g["name"] for g in server.api("GET", "/api/goals")] == ["Explore"]
    page = open_page(server.url + "/network")
    page.wait_for_function("() => window.dbnGraph.getElementById('behaviour:Explore').nonempty()")
    assert graph_names(page, '[kind = "goal"]') == ["Explore"]
    assert "Unexplored" in graph_names(page, '[kind = "proposition"]')
    goal_link = page.evaluate(
        "() => window.dbnGraph.edges('[type = \"goal\"]').map((e) =>"
        " [e.source().id(), e.target().id(), e.style('line-color')])"
    )
    assert goal_link == [["goal:Explore", "behaviour:Explore", "rgb(179,90,0)"]]
    environment_style = page.evaluate(
        "() => window.dbnGraph.edges('[type = \"environment\"]').style('line-style')"
    )
    assert environment_style == "dotted"

    # Energies and the selected behaviour follow each tick: the heading, the graph's mark
    # and Explore's label show the tick just stepped (read together, in one task).
    def shows_tick(tick: dict[str, Any]) -> None:
        energy = tick["energies"]["Explore"]
        page.wait_for_function(
            "([tick, selected, label]) => {"
            " const s = document.getElementById('network-selected').textContent;"
            " const marked = window.dbnGraph.nodes('.selected').map((n) => n.data('name'));"
            " const node = window.dbnGraph.getElementById('behaviour:Explore');"
            " return document.body.dataset.tick === String(tick) && s === (selected ?? 'none')"
            " && marked.length === (selected === null ? 0 : 1)"
            " && (selected === null || marked[0] === selected)"
            " && node.data('label') === label; }",
            arg=[tick["tick"], tick["selected"], f"Explore\n{to_fixed_2(energy)}"],
        )

    for _ in range(3):
        shows_tick(server.api("POST", "/api/runner/step")["tick"])
    label = page.evaluate("() => window.dbnGraph.getElementById('behaviour:Explore').data('label')")
    assert label.startswith("Explore\n")

    # The kitchen's tag adds its goal and behaviours to the drawing, live (no reload).
    for _ in range(100):
        tick = server.api("POST", "/api/runner/step")["tick"]
        if server.goal("Bake Cake") is not None:
            break
    bake = server.goal("Bake Cake")
    assert bake is not None and bake["status"] == "active", bake
    page.wait_for_function(
        "() => ['behaviour:Go to Kitchen', 'behaviour:Heat Oven', 'behaviour:Bake',"
        " 'goal:Bake Cake'].every((id) => window.dbnGraph.getElementById(id).nonempty())"
    )
    shows_tick(tick)
    network = server.api("GET", "/api/network")
    # Drawn: the network's nodes and every precondition of its behaviours (the layout
    # keeps a place for each, true or not).
    drawn = {(n["kind"], n["id"]) for n in network["nodes"]}
    for b in server.api("GET", "/api/behaviours"):
        if b["in_network"]:
            drawn |= {("proposition", p) for p in b["preconditions"]}
    expect(page.locator("#node-count")).to_have_text(str(len(drawn)))
    expect(page.locator("#link-count")).to_have_text(str(len(network["links"])))

    # Running at the tick rate, the page keeps up: a later tick, heading and mark agreeing.
    server.api("POST", "/api/runner/resume")
    wait_body_above(page, "tick", tick["tick"] + 2)
    page.wait_for_function(
        "() => { const s = document.getElementById('network-selected').textContent;"
        " const marked = window.dbnGraph.nodes('.selected').map((n) => n.data('name'));"
        " return marked.length === 1 && marked[0] === s; }",
        timeout=15_000,
    )
    server.api("POST", "/api/runner/pause")

    click_node(page, "behaviour:Explore")
    expect(page.locator("#details-name")).to_have_text("Explore")
    expect(page.locator("#details-pre")).to_have_text(re.compile(r"^Unexplored \((true|false)\)$"))
    expect(page.locator("#details-add")).to_have_text("Explored")
    expect(page.locator("#details-action")).to_contain_text("explore")
    rows = page.locator("#details-contributions tr")
    expect(rows.filter(has_text="goal")).to_contain_text("Explore")

    # The selected behaviour shows the energy each link brought it at the last decision.
    # It must still be drawn: a behaviour that served only a goal completed at that tick
    # has left the network, so the runner is stepped until the selection is on the graph.
    selected: str | None = None
    for _ in range(10):
        selected = page.evaluate(
            "() => { const s = document.getElementById('network-selected').textContent;"
            " return window.dbnGraph.getElementById('behaviour:' + s).nonempty() ? s : null; }"
        )
        if selected and selected != "none":
            break
        shows_tick(server.api("POST", "/api/runner/step")["tick"])
    assert selected and selected != "none"
    click_node(page, f"behaviour:{selected}")
    expect(page.locator("#details-name")).to_have_text(selected)
    expect(page.locator("#details-selected")).to_be_visible()
    expect(page.locator("#details-why-hint")).to_contain_text("Energy each link brought")
    amounts = page.locator("#details-contributions td.num").all_text_contents()
    assert amounts
    assert all(re.fullmatch(r"-?\d+\.\d\d|-?\d\.\d\de[+-]\d+", a) for a in amounts), amounts
    page.screenshot(path=screenshot_dir / "network-details.png")


def test_map_page_when_the_robot_moves_then_robot_path_and_explored_cells_are_drawn(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=4)
    page = open_page(server.url + "/map")
    wait_body_above(page, "explored", 0)
    explored = body_number(page, "explored")
    wait_body_above(page, "explored", explored)

    # Hold still on a tick with a planned path, then compare the drawing with the world.
    page.locator("#btn-pause").click()
    expect(page.locator("#runner-state")).to_have_text("paused")
    world = server.api("GET", "/api/world")
    for _ in range(30):
        if world["path"]:
            break
        server.api("POST", "/api/runner/step")
        world = server.api("GET", "/api/world")
    assert world["path"], "the robot never planned a path"
    x, y = world["robot"]
    expect(page.locator("#robot-position")).to_have_text(f"({x}, {y})")
    expect(page.locator("#path-length")).to_have_text(str(len(world["path"])))
    known = sum(cell != "0" for row in world["memory"] for cell in row)
    expect(page.locator("#explored-count")).to_have_text(
        f"{known} of {world['width'] * world['height']}"
    )
    wide = world["width"]
    assert canvas_pixel(page, world["robot"], wide) == ROBOT_RGB
    assert canvas_pixel(page, world["path"][-1], wide) == PATH_RGB
    assert canvas_pixel(page, [0, 0], wide) == WALL_RGB
    unexplored = next(
        [cx, cy]
        for cy, row in enumerate(world["memory"])
        for cx, cell in enumerate(row)
        if cell == "0"
    )
    assert canvas_pixel(page, unexplored, wide) == UNEXPLORED_RGB
    page.screenshot(path=screenshot_dir / "map-path.png")


def test_controls_when_paused_stepped_sped_up_and_reset_then_runner_and_charts_follow(
    live_server: Any, open_page: Any, scenarios: Any
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=10)
    page = open_page(server.url + "/charts")
    wait_body_above(page, "chartTicks", 3)
    page.locator("#btn-pause").click()
    expect(page.locator("#runner-state")).to_have_text("paused")
    tick = server.api("GET", "/api/runner")["tick"]
    # the ticks still being written when the pause came are published after it
    expect(page.locator("#tick-number")).to_have_text(str(tick), timeout=15_000)
    expect(page.locator("#chart-ticks")).to_have_text(str(tick), timeout=15_000)

    page.locator("#btn-step").click()
    expect(page.locator("#tick-number")).to_have_text(str(tick + 1))
    expect(page.locator("#chart-ticks")).to_have_text(str(tick + 1))
    assert "Explore" in page.evaluate("() => window.dbnCharts.selectedNames()")

    page.locator("#speed-input").fill("25")
    page.locator("#btn-speed").click()
    page.wait_for_function("() => document.getElementById('speed-input').value === '25'")
    server.wait_for(
        lambda: server.api("GET", "/api/runner")["tick_rate"] == 25, "the new tick rate", 5
    )

    run = server.api("GET", "/api/runner")["run_id"]
    page.locator("#seed-input").fill("7")
    page.locator("#btn-reset").click()
    # Reset asks first: keeping the run changes nothing.
    dialog = page.locator("#reset-dialog")
    expect(dialog).to_be_visible()
    expect(dialog).to_contain_text("seed 7")
    page.locator("#reset-cancel").click()
    expect(dialog).to_be_hidden()
    assert server.api("GET", "/api/runner")["run_id"] == run
    page.locator("#btn-reset").click()
    page.locator("#reset-confirm").click()
    runner = server.wait_for(
        lambda: (r := server.api("GET", "/api/runner"))["run_id"] != run and r, "a new run", 10
    )
    assert runner["seed"] == 7
    expect(page.locator("#seed-input")).to_have_value("7")
    expect(page.locator("#chart-ticks")).to_have_text(str(runner["tick"]))

    page.locator("#btn-resume").click()
    expect(page.locator("#runner-state")).to_have_text("running")
    wait_body_above(page, "chartTicks", runner["tick"])


def test_pages_when_the_service_restarts_then_they_reconnect_and_the_run_goes_on(
    live_server: Any, open_page: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(world_map=scenarios.HALL), tick_rate=4)
    goals = open_page(server.url + "/")
    charts = open_page(server.url + "/charts")
    explore = goals.locator("#current-goals .goal-card").filter(has_text="Explore")
    explore.locator(".goal-number").fill("40")
    explore.locator(".btn-update").click()
    expect(explore.locator(".goal-motivation")).to_have_text("40%")
    wait_body_above(charts, "chartTicks", 3)

    server.stop()
    expect(goals.locator("#live-status")).not_to_have_attribute("data-state", "open")
    # While the server is away: "disconnected", the runner state unknown, controls off.
    expect(goals.locator("#live-status")).to_contain_text("disconnected")
    expect(goals.locator("#runner-state")).to_have_text("unknown (disconnected)")
    for control in ("#btn-pause", "#btn-resume", "#btn-step", "#btn-reset", "#btn-speed"):
        expect(goals.locator(control)).to_be_disabled()
    expect(explore.locator(".btn-update")).to_be_disabled()
    expect(charts.locator("#btn-step")).to_be_disabled()
    goals.screenshot(path=screenshot_dir / "goals-disconnected.png")
    shown = body_number(charts, "lastTick")
    server.start()
    expect(goals.locator("#live-status")).to_have_attribute("data-state", "open", timeout=30_000)
    expect(goals.locator("#btn-step")).to_be_enabled()
    expect(explore.locator(".btn-update")).to_be_enabled()
    expect(goals.locator("#runner-state")).to_have_text("running")
    expect(charts.locator("#live-status")).to_have_attribute("data-state", "open", timeout=30_000)
    expect(goals.locator("#client-count")).to_have_text("2")

    # The same run continues: the motivation kept, the charts carry on from their ticks.
    expect(explore.locator(".goal-motivation")).to_have_text("40%")
    wait_body_above(charts, "lastTick", shown + 2)
    kept = charts.evaluate("() => window.dbnCharts.firstTick()")
    assert kept == 1
