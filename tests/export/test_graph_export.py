"""Graph export (`app.export`): the network view as networkx, GraphML, node-link JSON, DOT."""

from __future__ import annotations

import io
import json
from typing import Any

import networkx as nx
import pydot
import pytest

from app.export import export, scenario_network, to_graph
from app.scenarios.loader import load_scenario

PYDOT_PARSER = pytest.mark.filterwarnings("ignore:'.*' deprecated - use:DeprecationWarning:pydot")
"""pydot's DOT parser still calls pyparsing's old camelCase names (pydot 4.0.1, pyparsing
3.3 warns); writing DOT does not touch it."""

VIEW: dict[str, Any] = {
    "nodes": [
        {"id": "Bake Cake", "kind": "goal", "energy": 3.0},
        {"id": "Mix", "kind": "behaviour", "energy": 1.5},
        {"id": "Bake", "kind": "behaviour", "energy": 0.25},
        {"id": "Near Kitchen", "kind": "proposition", "energy": None},
    ],
    "links": [
        {
            "type": "goal",
            "source": "Bake Cake",
            "target": "Bake",
            "proposition": "Bake Cake",
            "goals": ["Bake Cake"],
        },
        {
            "type": "environment",
            "source": "Near Kitchen",
            "target": "Mix",
            "proposition": "Near Kitchen",
            "goals": [],
        },
        {
            "type": "predecessor",
            "source": "Bake",
            "target": "Mix",
            "proposition": "Mixed",
            "goals": ["Bake Cake", "Explore"],
        },
        {
            "type": "conflictor",
            "source": "Bake",
            "target": "Mix",
            "proposition": "Unmixed",
            "goals": ["Bake Cake"],
        },
    ],
}


def test_to_graph_when_two_links_join_two_behaviours_then_both_kept_as_parallel_edges() -> None:
    graph = to_graph(VIEW)

    assert isinstance(graph, nx.MultiDiGraph)
    assert sorted(graph.nodes) == ["Bake", "Bake Cake", "Mix", "Near Kitchen"]
    assert graph.number_of_edges() == 4
    between = graph.get_edge_data("Bake", "Mix")
    assert sorted(d["type"] for d in between.values()) == ["conflictor", "predecessor"]
    assert graph.nodes["Near Kitchen"] == {"kind": "proposition", "energy": None}
    assert graph.nodes["Mix"] == {"kind": "behaviour", "energy": 1.5}


def test_to_graph_when_a_link_end_is_no_node_then_added_as_proposition() -> None:
    view = {"nodes": [], "links": [{"type": "environment", "source": "P", "target": "A"}]}

    graph = to_graph(view)

    assert graph.nodes["P"]["kind"] == "proposition"
    assert graph.nodes["A"]["kind"] == "proposition"
    assert graph.edges["P", "A", 0]["goals"] == []


def test_graphml_when_read_back_then_same_nodes_edges_and_attributes() -> None:
    text = export(VIEW, "graphml")

    back = nx.read_graphml(io.BytesIO(text.encode()), force_multigraph=True)

    assert isinstance(back, nx.MultiDiGraph)
    assert sorted(back.nodes) == sorted(n["id"] for n in VIEW["nodes"])
    assert back.nodes["Bake Cake"] == {"kind": "goal", "energy": 3.0}
    assert back.nodes["Bake"] == {"kind": "behaviour", "energy": 0.25}
    assert back.nodes["Near Kitchen"] == {"kind": "proposition"}  # no energy: left out
    edges = sorted(
        (s, t, d["type"], d["proposition"], tuple(json.loads(d["goals"])))
        for s, t, d in back.edges(data=True)
    )
    expected = sorted(
        (lk["source"], lk["target"], lk["type"], lk["proposition"], tuple(lk["goals"]))
        for lk in VIEW["links"]
    )
    assert edges == expected


def test_node_link_json_when_loaded_by_networkx_then_same_graph() -> None:
    data = json.loads(export(VIEW, "json"))

    back = nx.node_link_graph(data, edges="links")

    assert data["multigraph"] is True and data["directed"] is True
    assert nx.utils.graphs_equal(back, to_graph(VIEW))
    predecessor = next(lk for lk in data["links"] if lk["type"] == "predecessor")
    assert predecessor["goals"] == ["Bake Cake", "Explore"]


@PYDOT_PARSER
def test_dot_when_parsed_by_pydot_then_every_node_and_link_with_its_style() -> None:
    text = export(VIEW, "dot")

    (graph,) = pydot.graph_from_dot_data(text)

    labels = {n.get_name(): n.get("tooltip").strip('"') for n in graph.get_nodes()}
    assert sorted(labels.values()) == sorted(n["id"] for n in VIEW["nodes"])
    by_name = {v: k for k, v in labels.items()}
    styles = {
        (labels[e.get_source()], labels[e.get_destination()], e.get("type").strip('"')): (
            e.get("color").strip('"'),
            e.get("style").strip('"'),
            (e.get("arrowhead") or "normal").strip('"'),
        )
        for e in graph.get_edges()
    }
    assert len(styles) == 4
    assert styles["Bake", "Mix", "conflictor"] == ("#c0392b", "solid", "tee")
    assert styles["Bake", "Mix", "predecessor"] == ("#2f6fde", "solid", "normal")
    assert styles["Near Kitchen", "Mix", "environment"] == ("#95a5a6", "dotted", "normal")
    assert styles["Bake Cake", "Bake", "goal"][0] != styles["Bake", "Mix", "predecessor"][0]
    assert by_name["Bake Cake"].startswith("n")


HOSTILE = ["node", "a:b", 'x"; evil -> n0; "', "back\\slash", "two\nlines", "-1", "{}"]


@PYDOT_PARSER
@pytest.mark.parametrize("name", HOSTILE)
def test_dot_when_a_name_from_a_tag_is_hostile_then_it_stays_one_label(name: str) -> None:
    view = {
        "nodes": [{"id": name, "kind": "behaviour", "energy": 1.0}],
        "links": [{"type": "environment", "source": "P", "target": name, "proposition": "P"}],
    }

    (graph,) = pydot.graph_from_dot_data(export(view, "dot"))

    nodes = [n for n in graph.get_nodes() if n.get_name() not in ("node", "edge", "graph")]
    assert [n.get_name() for n in nodes] == ["n0", "n1"]
    assert len(graph.get_edges()) == 1
    tooltip = nodes[0].get("tooltip")
    unescaped = tooltip[1:-1].replace("\\n", "\n").replace('\\"', '"').replace("\\\\", "\\")
    assert unescaped == name


def test_scenario_network_when_dbn_cake_runs_then_it_learns_the_kitchen_network() -> None:
    spec = load_scenario("dbn-cake")

    start = scenario_network(spec, seed=0, ticks=0)
    later = scenario_network(spec, seed=0, ticks=200)

    assert {n["id"] for n in start["nodes"] if n["kind"] == "behaviour"} == {"Move to Unexplored"}
    behaviours = {n["id"] for n in later["nodes"] if n["kind"] == "behaviour"}
    assert "Bake" in behaviours or "Heat Oven" in behaviours
    assert scenario_network(spec, seed=0, ticks=200) == later


def test_scenario_network_when_closed_world_then_energies_as_dbn_spread() -> None:
    spec = load_scenario("fig-4-8")

    view = scenario_network(spec, seed=0, ticks=10)

    from app.scenarios.closed_world import spread_iterations

    expected = spread_iterations(spec, [10], seed=0)["iterations"]["10"]
    energies = {n["id"]: n["energy"] for n in view["nodes"] if n["kind"] == "behaviour"}
    assert energies == pytest.approx({k: v for k, v in expected.items() if k in energies})
    assert len(energies) == 8
