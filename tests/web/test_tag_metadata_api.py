"""GET /api/tags shows each tag's validated metadata and the reasons an expired or older
tag was ignored; GET /api/network lists ontology matches (issue 12 items 3 and 4), against
the real agent and a real SQLite file."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import anyio
import pytest

from app.settings import Settings
from tests.web.real import real_service, steps

pytestmark = pytest.mark.anyio


@pytest.fixture
def settings(database_url: str) -> Callable[[str], Settings]:
    def make(scenario: str) -> Settings:
        return Settings(database_url=database_url, scenario=scenario, seed=0, start_running=False)

    return make


async def test_tags_when_versions_and_expiry_then_metadata_and_reasons_listed(
    settings: Callable[[str], Settings],
) -> None:
    with anyio.fail_after(120):
        async with real_service(settings("office-versions")) as client:
            await steps(client, 70)
            tags: list[dict[str, Any]] = (await client.get("/api/tags")).json()
    printer = [t for t in tags if t["object"] == "printer"]
    assert [(t["accepted"], t["metadata"]["version"]) for t in printer] == [
        (True, "1.0"),
        (True, "1.1"),
    ]
    assert printer[1]["metadata"] == {
        "maker": "PrintCo",
        "version": "1.1",
        "model": "LX-1",
        "note": "toner cartridge built in",
    }
    paper = next(t for t in tags if t["object"] == "paper")
    assert paper["metadata"] == {"maker": "Stationers", "version": 7, "sheets": 500}
    [notice] = [t for t in tags if t["object"] == "notice"]
    assert notice["accepted"] is False
    assert notice["reason"].startswith("tag expired at 2018-12-31T00:00:00Z (read at tick ")
    assert notice["metadata"]["expires"] == "2018-12-31T00:00:00Z"


async def test_network_when_ontology_then_nodes_carry_matches(
    settings: Callable[[str], Settings],
) -> None:
    with anyio.fail_after(120):
        async with real_service(settings("cafe-ontology")) as client:
            for _ in range(300):
                await steps(client, 1)
                nodes = (await client.get("/api/network")).json()["nodes"]
                brew = next((n for n in nodes if n["id"] == "Brew Coffee"), None)
                if brew is not None:
                    break
    assert brew is not None
    assert "Have Cup ≡ Have Mug" in brew["matches"]
