"""Browser check of issue 12 items 3 and 4: the tag panel shows a tag's metadata and the
rejection of an expired or older tag; the behaviour details list its ontology matches."""

from __future__ import annotations

from typing import Any

import pytest
from playwright.sync_api import expect

pytestmark = pytest.mark.browser

TIMEOUT_MS = 40_000


def test_tag_panel_when_tags_carry_metadata_then_maker_version_and_free_keys_are_shown(
    live_server: Any, open_page: Any
) -> None:
    server = live_server("office-versions", tick_rate=20)
    page = open_page(server.url + "/network")
    printer = page.locator("#tag-list li.tag-accepted").filter(has_text="printer")
    expect(printer.first).to_be_visible(timeout=TIMEOUT_MS)
    meta = page.locator("#tag-list li.tag-accepted .tag-meta").filter(has_text="PrintCo")
    expect(meta.first).to_contain_text("maker: PrintCo", timeout=TIMEOUT_MS)
    expect(meta.first).to_contain_text("model: LX-1")
    expect(page.locator("#tag-list .tag-meta").filter(has_text="version: 1.1")).to_have_count(
        1, timeout=TIMEOUT_MS
    )
    expired = page.locator("#tag-list li.tag-rejected").filter(has_text="notice")
    expect(expired).to_contain_text("tag expired at 2018-12-31T00:00:00Z", timeout=TIMEOUT_MS)


def test_network_details_when_ontology_matched_then_matches_are_listed(
    live_server: Any, open_page: Any
) -> None:
    server = live_server("cafe-ontology", tick_rate=20)
    server.wait_for(
        lambda: any(
            "Have Cup ≡ Have Mug" in n.get("matches", [])
            for n in server.api("GET", "/api/network")["nodes"]
        ),
        "Brew Coffee learned with its ontology match",
        timeout=60,
    )
    server.api("POST", "/api/runner/pause")
    page = open_page(server.url + "/network")
    button = page.locator("#node-table-body button", has_text="Brew Coffee")
    expect(button).to_be_visible(timeout=TIMEOUT_MS)
    button.click()
    expect(page.locator("#details-matches")).to_contain_text("Have Cup ≡ Have Mug")
