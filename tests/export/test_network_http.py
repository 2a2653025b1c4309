"""GET /api/network?format=…&tick=…: the exports served by the real app and SQLite file."""

from __future__ import annotations

import io
import json
from collections.abc import AsyncIterator
from typing import Any

import httpx
import networkx as nx
import pydot
import pytest

from app.settings import Settings
from app.web.app import create_app
from tests.web.conftest import database_url, migrated_template  # noqa: F401 (fixtures)

pytestmark = pytest.mark.anyio

TICKS = 150
"""Enough for the robot of dbn-cake, seed 0, to have read the kitchen's tag."""


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
async def client(database_url: str) -> AsyncIterator[httpx.AsyncClient]:  # noqa: F811
    settings = Settings(database_url=database_url, scenario="dbn-cake", seed=0, start_running=False)
    app = create_app(settings)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://test") as http:
            for _ in range(TICKS):
                assert (await http.post("/api/runner/step")).status_code == 200
            yield http


async def _plain(client: httpx.AsyncClient) -> dict[str, Any]:
    response = await client.get("/api/network")
    assert response.status_code == 200
    data: dict[str, Any] = response.json()
    return data


async def test_network_when_no_format_then_the_gui_json_unchanged(
    client: httpx.AsyncClient,
) -> None:
    data = await _plain(client)

    assert set(data) == {"nodes", "links"}
    assert {n["kind"] for n in data["nodes"]} == {"goal", "behaviour", "proposition"}
    assert "content-disposition" not in (await client.get("/api/network")).headers


async def test_network_when_graphml_then_graphml_download_of_the_same_network(
    client: httpx.AsyncClient,
) -> None:
    plain = await _plain(client)

    response = await client.get("/api/network", params={"format": "graphml"})

    assert response.status_code == 200
    assert response.headers["content-type"] == "application/graphml+xml; charset=utf-8"
    assert response.headers["content-disposition"] == (
        f'attachment; filename="dbn-run-1-tick-{TICKS}-network.graphml"'
    )
    graph = nx.read_graphml(io.BytesIO(response.content), force_multigraph=True)
    assert sorted(graph.nodes) == sorted(n["id"] for n in plain["nodes"])
    assert graph.number_of_edges() == len(plain["links"])
    kinds = {n["id"]: n["kind"] for n in plain["nodes"]}
    assert {node: d["kind"] for node, d in graph.nodes(data=True)} == kinds


async def test_network_when_json_then_node_link_data(client: httpx.AsyncClient) -> None:
    plain = await _plain(client)

    response = await client.get("/api/network", params={"format": "json"})

    assert response.headers["content-type"] == "application/json; charset=utf-8"
    assert response.headers["content-disposition"].endswith('-network.json"')
    graph = nx.node_link_graph(response.json(), edges="links")
    edges = sorted((s, t, d["type"]) for s, t, d in graph.edges(data=True))
    assert edges == sorted((lk["source"], lk["target"], lk["type"]) for lk in plain["links"])


@pytest.mark.filterwarnings("ignore:'.*' deprecated - use:DeprecationWarning:pydot")
async def test_network_when_dot_then_pydot_parses_it(client: httpx.AsyncClient) -> None:
    plain = await _plain(client)

    response = await client.get("/api/network", params={"format": "dot"})

    assert response.headers["content-type"] == "text/vnd.graphviz; charset=utf-8"
    assert response.headers["content-disposition"].endswith('-network.dot"')
    (graph,) = pydot.graph_from_dot_data(response.text)
    assert len(graph.get_nodes()) == len(plain["nodes"])
    assert len(graph.get_edges()) == len(plain["links"])


@pytest.mark.parametrize("bad", ["svg", "GRAPHML", ""])
async def test_network_when_format_unknown_then_422_naming_the_field(
    client: httpx.AsyncClient, bad: str
) -> None:
    response = await client.get("/api/network", params={"format": bad})

    assert response.status_code == 422
    assert json.dumps(response.json()).count("format") >= 1


async def test_network_when_tick_is_latest_then_served(client: httpx.AsyncClient) -> None:
    response = await client.get("/api/network", params={"tick": TICKS, "format": "json"})

    assert response.status_code == 200
    assert f"tick-{TICKS}-" in response.headers["content-disposition"]


async def test_network_when_tick_is_past_then_404_saying_only_the_latest_is_stored(
    client: httpx.AsyncClient,
) -> None:
    past = await client.get("/api/network", params={"tick": 3})
    future = await client.get("/api/network", params={"tick": TICKS + 5})
    negative = await client.get("/api/network", params={"tick": -1})

    assert past.status_code == 404
    assert "latest tick only" in past.json()["detail"]
    assert f"tick {TICKS}" in past.json()["detail"]
    assert future.status_code == 404
    assert f"no tick {TICKS + 5}" in future.json()["detail"]
    assert negative.status_code == 422
