"""Decision records as the service takes, stores and shows them (`GET /api/ticks/{tick}`).

A decision record (`app.engine.record`, made when `Agent.record_decisions` is set) is
taken by `capture` together with the world and the goals of the tick. By default the
service's agent makes none and ``GET /api/ticks/{tick}`` recomputes the record of a
stored tick by replay (`app.web.past.replayed_record`) into exactly the answer the store
would give; with ``history.store_records`` every tick's record is taken under the
runner's lock and the store keeps it compactly:

- per tick (``ticks.record``, one JSON column of the row the tick writes anyway): the
  numbers of the decision (selected, runner-up, margin, reason, threshold, iterations,
  committed, executable behaviours, every behaviour's non-zero commitment bonus and
  non-zero parts by index; version 1 kept one bonus for all the committed),
  the robot's position, path and held object, and the ids of the structures in force;
  the energies are the row's own ``energies``;
- structures (``structures``), written only when they change: ``network`` (nodes
  without energies and the links of the decision's state) and ``goals`` (the goals'
  views). The world (memory map, objects) changes nearly every tick while the robot
  explores, so it stays in the tick's record.

`expand` puts a stored tick back into the API's shape: ``{"tick", "selected",
"runner_up", "margin", "reason", "threshold", "iterations", "behaviours": [{"name",
"energy", "executable", "bonus", "parts"}], "network": {"nodes", "links"}, "world",
"goals"}``, network nodes with the tick's energies (goal nodes: the motivation the
network saw). A tick in which a high-level behaviour ran its sub-network
(`app.agent.hierarchy`) also has ``subnetworks`` (each level's path, sub-goals, selected
behaviour, energies, executable behaviours, threshold and iterations, top down) and
``executed`` (the low-level behaviour whose action ran); other ticks have ``[]`` and null.
``avoided`` lists the behaviours the dead-end guard kept out of the network that tick
(`app.agent.traps`: behaviour, goals, reason; stored only when there are some).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from app.engine.record import PART_NAMES

STRUCTURE_KINDS = ("network", "goals")
RECORD_VERSION = 2


@dataclasses.dataclass(frozen=True)
class DecisionCapture:
    """One tick's decision record with its world and goals, as taken from the agent."""

    decision: dict[str, Any]
    """`DecisionRecord.as_dict(steps=True)`."""
    committed: list[str]
    network: dict[str, Any]
    goals: list[dict[str, Any]]
    world: dict[str, Any]
    """`Agent.world()` after the tick."""
    subnetworks: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    """The sub-networks' decisions under the selected behaviour, top down."""
    executed: str | None = None
    avoided: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    """Behaviours the dead-end guard kept out of the network (`app.agent.traps`)."""

    def structure(self, kind: str) -> Any:
        return self.network if kind == "network" else self.goals


def capture(agent: Any, outcome: Any) -> DecisionCapture | None:
    """The decision record of the tick `agent` just made (`outcome` = its `TickResult`),
    with the world and the goals after it; None when the tick carries none."""
    record = getattr(outcome, "record", None)
    if not record:
        return None
    from app.agent.agent import Agent
    from app.web.convert import jsonable

    trusted = isinstance(agent, Agent)  # its goals and world are plain JSON data already

    return DecisionCapture(
        decision=record["decision"],
        committed=list(record.get("committed", [])),
        network=record["network"],
        goals=agent.goals() if trusted else jsonable(agent.goals()),
        world=agent.world() if trusted else jsonable(agent.world()),
        subnetworks=[level.as_dict() for level in getattr(outcome, "subnetworks", ())],
        executed=getattr(outcome, "executed", None),
        avoided=[dict(v) for v in getattr(outcome, "avoided", ())],
    )


def compact(capture: DecisionCapture, refs: Mapping[str, int]) -> dict[str, Any]:
    """The per-tick part of a record (module docstring); `refs`: structure kind → id."""
    decision = capture.decision
    behaviours = decision["behaviours"]
    index = {b["name"]: i for i, b in enumerate(behaviours)}
    return {
        "v": RECORD_VERSION,
        "names": [b["name"] for b in behaviours],
        "selected": decision["selected"],
        "runner_up": decision["runner_up"],
        "margin": decision["margin"],
        "reason": decision["reason"],
        "threshold": decision["threshold"],
        "iterations": decision["iterations"],
        "executable": [i for i, b in enumerate(behaviours) if b["executable"]],
        "bonuses": [[i, b["bonus"]] for i, b in enumerate(behaviours) if b["bonus"]],
        "committed": [index[n] for n in capture.committed if n in index],
        "parts": [
            [[k, value] for k, value in enumerate(b["parts"].values()) if value] for b in behaviours
        ],
        "world": capture.world,
        "refs": dict(refs),
        **(
            {"subnetworks": capture.subnetworks, "executed": capture.executed}
            if capture.subnetworks
            else {}
        ),
        **({"avoided": capture.avoided} if capture.avoided else {}),
    }


def expand(
    tick: int,
    energies: Mapping[str, float],
    record: Mapping[str, Any],
    structures: Mapping[str, Any],
) -> dict[str, Any]:
    """A stored tick in the API's shape (module docstring); `structures`: kind → data."""
    names: list[str] = record["names"]
    executable = set(record["executable"])
    if "bonuses" in record:
        bonuses = {int(i): float(value) for i, value in record["bonuses"]}
    else:  # version 1: one bonus for every committed behaviour
        bonuses = dict.fromkeys(record["bonused"], float(record["bonus"]))
    behaviours = []
    for i, name in enumerate(names):
        parts = dict.fromkeys(PART_NAMES, 0.0)
        for k, value in record["parts"][i]:
            parts[PART_NAMES[k]] = value
        behaviours.append(
            {
                "name": name,
                "energy": float(energies.get(name, 0.0)),
                "executable": i in executable,
                "bonus": bonuses.get(i, 0.0),
                "parts": parts,
            }
        )
    goals: list[dict[str, Any]] = structures.get("goals") or []
    return {
        "tick": tick,
        "selected": record["selected"],
        "runner_up": record["runner_up"],
        "margin": record["margin"],
        "reason": record["reason"],
        "threshold": record["threshold"],
        "iterations": record["iterations"],
        "committed": [names[i] for i in record["committed"]],
        "behaviours": behaviours,
        "network": network_view(structures.get("network"), energies),
        "world": record["world"],
        "goals": goals,
        "subnetworks": record.get("subnetworks", []),
        "executed": record.get("executed"),
        "avoided": record.get("avoided", []),
    }


def network_view(structure: Mapping[str, Any] | None, energies: Mapping[str, float]) -> Any:
    """The stored network structure with the tick's energies on its behaviour nodes."""
    if structure is None:
        return {"nodes": [], "links": []}
    nodes = []
    for node in structure["nodes"]:
        energy: float | None = None
        if node["kind"] == "behaviour":
            energy = float(energies.get(node["id"], 0.0))
        elif node["kind"] == "goal":
            energy = node.get("motivation")
        nodes.append({**node, "energy": energy})
    return {"nodes": nodes, "links": structure["links"]}


def live_view(tick: int, capture: DecisionCapture) -> dict[str, Any]:
    """A decision just made (what-if) in the API's shape, without going through the store."""
    structures = {kind: capture.structure(kind) for kind in STRUCTURE_KINDS}
    energies = {b["name"]: b["energy"] for b in capture.decision["behaviours"]}
    return expand(tick, energies, compact(capture, {}), structures)
