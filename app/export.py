"""Graph export of the behaviour network: networkx, GraphML, node-link JSON and DOT.

The input is the network view the agent and the service show (`Agent.network()`,
`GET /api/network`): ``nodes`` with ``id``, ``kind`` (goal, behaviour, proposition) and
``energy`` (a goal's motivation as the network sees it, a behaviour's activation, None for
a proposition), and ``links`` with ``type``, ``source``, ``target``, ``proposition`` and
``goals`` (the goals the link contributes to, figure 4-4). `to_graph` turns it into a
`networkx.MultiDiGraph` (two behaviours can be joined by several links: one per type and
proposition); the writers serialise that graph:

- **GraphML** keeps scalars only: ``goals`` is written as a JSON array in a string
  (``'["Bake Cake"]'``) and a missing value (a proposition's energy, a link without
  proposition) is left out rather than written as an empty string;
- **node-link JSON** is `networkx.node_link_data` with ``edges="links"``, values as they
  are (lists stay lists, None stays null);
- **DOT** (pydot) names nodes ``n0, n1, …`` and writes the real name as the label,
  escaped, since names come from wireless tags (untrusted) and DOT gives meaning to
  keywords (``node``), ports (``a:b``) and quotes. Node kinds differ by shape and colour,
  link types by colour, line style and arrowhead, the palette of the GUI.

`scenario_network` builds the view of a scenario without a service (`dbn network`).
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import networkx as nx
import pydot

from app.engine.model import WorldState
from app.scenarios.schema import ScenarioSpec

_Element = TypeVar("_Element", pydot.Node, pydot.Edge)
ExportFormat = Literal["graphml", "json", "dot"]


@dataclass(frozen=True)
class FormatInfo:
    """How a format is served: its media type and file extension."""

    media_type: str
    extension: str


FORMATS: dict[str, FormatInfo] = {
    "graphml": FormatInfo("application/graphml+xml", "graphml"),
    "json": FormatInfo("application/json", "json"),
    "dot": FormatInfo("text/vnd.graphviz", "dot"),
}
"""Export formats by name (``dot``'s media type is the IANA-registered one)."""

NODE_STYLE: dict[str, dict[str, str]] = {
    "goal": {"shape": "doubleoctagon", "style": "filled", "fillcolor": "#f6c85f"},
    "behaviour": {"shape": "box", "style": "rounded,filled", "fillcolor": "#6fb1e4"},
    "proposition": {"shape": "ellipse", "style": "filled", "fillcolor": "#d9d9d9"},
}
LINK_STYLE: dict[str, dict[str, str]] = {
    "predecessor": {"color": "#2f6fde", "style": "solid"},
    "successor": {"color": "#27ae60", "style": "dashed"},
    "conflictor": {"color": "#c0392b", "style": "solid", "arrowhead": "tee"},
    "environment": {"color": "#95a5a6", "style": "dotted"},
    "goal": {"color": "#e67e22", "style": "bold"},
    "protected_goal": {"color": "#8e44ad", "style": "dashed", "arrowhead": "tee"},
}
"""The GUI's link palette (static/js/network.js); inhibiting links end in a bar (tee)."""


def to_graph(view: Mapping[str, Any]) -> nx.MultiDiGraph:
    """The network view as a MultiDiGraph: node attributes ``kind``, ``energy``; edge
    attributes ``type``, ``proposition``, ``goals`` (a list); edge keys are the links'
    positions in the view, so several links between two nodes stay apart.

    A link whose end is not among the nodes adds that end as a ``proposition`` node.
    """
    graph: nx.MultiDiGraph = nx.MultiDiGraph(name="behaviour network")
    for node in view.get("nodes", []):
        energy = node.get("energy")
        graph.add_node(
            str(node["id"]),
            kind=str(node.get("kind", "proposition")),
            energy=None if energy is None else float(energy),
        )
    for index, link in enumerate(view.get("links", [])):
        source, target = str(link["source"]), str(link["target"])
        for end in (source, target):
            if end not in graph:
                graph.add_node(end, kind="proposition", energy=None)
        proposition = link.get("proposition")
        graph.add_edge(
            source,
            target,
            key=index,
            type=str(link["type"]),
            proposition=None if proposition is None else str(proposition),
            goals=[str(g) for g in link.get("goals", [])],
        )
    return graph


def _scalars(attributes: Mapping[str, Any]) -> dict[str, str | float | int | bool]:
    """GraphML's attribute values: lists as JSON text, None left out."""
    out: dict[str, str | float | int | bool] = {}
    for key, value in attributes.items():
        if value is None:
            continue
        if isinstance(value, list | tuple | dict):
            out[key] = json.dumps(value, ensure_ascii=False)
        elif isinstance(value, str | float | int | bool):
            out[key] = value
        else:
            out[key] = str(value)
    return out


def to_graphml(graph: nx.MultiDiGraph) -> str:
    """GraphML text of the graph (attributes made scalar by `_scalars`)."""
    flat: nx.MultiDiGraph = nx.MultiDiGraph(name=graph.graph.get("name", ""))
    for node, data in graph.nodes(data=True):
        flat.add_node(node, **_scalars(data))
    for source, target, key, data in graph.edges(keys=True, data=True):
        flat.add_edge(source, target, key=key, **_scalars(data))
    buffer = io.BytesIO()
    nx.write_graphml(flat, buffer, encoding="utf-8", prettyprint=True)
    return buffer.getvalue().decode("utf-8")


def to_node_link(graph: nx.MultiDiGraph) -> dict[str, Any]:
    """networkx node-link data (``nodes``, ``links`` with ``source``, ``target``, ``key``)."""
    data: dict[str, Any] = nx.node_link_data(graph, edges="links")
    return data


def _dot_text(text: str) -> str:
    """A DOT quoted string: backslash, quote and line breaks escaped."""
    escaped = text.replace("\\", "\\\\").replace('"', '\\"')
    escaped = escaped.replace("\r\n", "\n").replace("\r", "\n").replace("\n", "\\n")
    return f'"{escaped}"'


def _with(element: _Element, attributes: Mapping[str, str]) -> _Element:
    for key, value in attributes.items():
        element.set(key, _dot_text(value))
    return element


def to_dot(graph: nx.MultiDiGraph) -> str:
    """DOT text (pydot): nodes ``n0…`` labelled with their names, styled by kind; links
    styled by type and labelled with their proposition."""
    dot = pydot.Dot("behaviour_network", graph_type="digraph", rankdir="LR")
    ids: dict[str, str] = {}
    for index, (node, data) in enumerate(graph.nodes(data=True)):
        ids[node] = f"n{index}"
        kind = str(data.get("kind", "proposition"))
        attributes = dict(NODE_STYLE.get(kind, NODE_STYLE["proposition"]))
        energy = data.get("energy")
        label = node if energy is None else f"{node}\n{float(energy):.2f}"
        attributes.update(label=label, tooltip=node, kind=kind)
        dot.add_node(_with(pydot.Node(ids[node]), attributes))
    for source, target, data in graph.edges(data=True):
        link_type = str(data.get("type", ""))
        attributes = dict(LINK_STYLE.get(link_type, {}))
        proposition = data.get("proposition")
        if proposition is not None:
            attributes["label"] = str(proposition)
        attributes["type"] = link_type
        attributes["goals"] = json.dumps(data.get("goals", []), ensure_ascii=False)
        dot.add_edge(_with(pydot.Edge(ids[source], ids[target]), attributes))
    text: str = dot.to_string()
    return text


def export(view: Mapping[str, Any], fmt: ExportFormat) -> str:
    """The network view written in `fmt` (``graphml``, ``json`` node-link, ``dot``)."""
    graph = to_graph(view)
    if fmt == "graphml":
        return to_graphml(graph)
    if fmt == "dot":
        return to_dot(graph)
    return json.dumps(to_node_link(graph), ensure_ascii=False, allow_nan=False, indent=2)


def scenario_network(spec: ScenarioSpec, *, seed: int, ticks: int = 0) -> dict[str, Any]:
    """The network view of a scenario without a service.

    Grid scenario: the agent's network after `ticks` ticks (placement drawn from `seed`).
    Closed world: the network of its initial `state`, energies after `ticks` spreading
    iterations executing nothing (as `dbn spread`; 0 gives zero energies).
    """
    if ticks < 0:
        raise ValueError("ticks must be at least 0")
    if spec.world is not None:
        from app.agent.agent import Agent

        agent = Agent.from_scenario(spec, seed=seed)
        for _ in range(ticks):
            agent.tick()
        return agent.network()

    from app.scenarios.build import initial_state, network_from_spec

    network = network_from_spec(spec, seed=seed)
    state: WorldState = initial_state(spec)
    energies = network.spread(state, ticks) if ticks else {}
    nodes: list[dict[str, Any]] = [
        {"id": g.name, "kind": "goal", "energy": g.motivation} for g in network.goals
    ]
    nodes += [
        {"id": b.name, "kind": "behaviour", "energy": energies.get(b.name, 0.0)}
        for b in network.behaviours
    ]
    taken = {n["id"] for n in nodes}
    links = network.view(state).links
    for link in links:
        if link.source not in taken:
            taken.add(link.source)
            nodes.append({"id": link.source, "kind": "proposition", "energy": None})
    return {"nodes": nodes, "links": [link.as_dict() for link in links]}
