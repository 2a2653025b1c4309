"""The export bar of the behaviour net page in real Chromium: PNG, SVG and JSON downloads
of the drawing, and the GraphML / node-link / DOT links to GET /api/network."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import pytest

from tests.browser.conftest import (  # noqa: F401 (fixtures)
    browser,
    live_server,
    open_page,
    page_problems,
    screenshot_dir,
)

pytestmark = pytest.mark.browser


def _download(page: Any, button: str, tmp_path: Path) -> tuple[str, bytes]:
    with page.expect_download() as info:
        page.click(button)
    download = info.value
    target = tmp_path / download.suggested_filename
    download.save_as(target)
    return download.suggested_filename, target.read_bytes()


def test_export_buttons_when_clicked_then_png_svg_and_json_of_the_drawn_network(
    live_server: Any,  # noqa: F811
    open_page: Any,  # noqa: F811
    tmp_path: Path,
    screenshot_dir: Path,  # noqa: F811
) -> None:
    server = live_server("dbn-cake", tick_rate=50.0)
    server.wait_for(lambda: server.goal("Bake Cake"), "Bake Cake discovered", timeout=60.0)
    server.api("POST", "/api/runner/pause")
    page = open_page(f"{server.url}/network")
    page.wait_for_function("() => window.dbnGraph && window.dbnGraph.nodes().length > 3")
    drawn = page.evaluate("() => window.dbnGraph.nodes().length")
    page.screenshot(path=str(screenshot_dir / "network-export.png"))

    png_name, png = _download(page, "#export-png", tmp_path)
    svg_name, svg = _download(page, "#export-svg", tmp_path)
    json_name, data = _download(page, "#export-json", tmp_path)

    assert png_name.startswith("dbn-network-tick-") and png_name.endswith(".png")
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert svg_name.endswith(".svg")
    root = ElementTree.fromstring(svg)  # well-formed: every label was escaped
    svg_ns = "{http://www.w3.org/2000/svg}"
    shapes = [e for e in root if e.tag in (f"{svg_ns}rect", f"{svg_ns}ellipse")][1:]
    assert len(shapes) == drawn  # the first rect is the background
    assert "Bake" in "".join(root.itertext())
    assert root.findall(f"{svg_ns}line")
    assert json_name.endswith(".json")
    assert len(json.loads(data)["elements"]["nodes"]) == drawn
    assert page.text_content("#export-message") == f"saved {json_name}"

    graphml = page.get_attribute("#network-export a[href*=graphml]", "href")
    response = server.client.get(server.url + graphml)
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("application/graphml+xml")
