"""`dbn validate`: a scenario checked against its schema, then read for likely mistakes.

Errors make a scenario unusable (the loader's `ScenarioError`: not JSON, off-schema, a
world whose map does not parse). Warnings are what loads but probably does not do what its
author meant, found by reading the scenario and every tag in it the way the robot would:

- an action whose target is no object of the world;
- a behaviour that serves no goal: nothing it adds is a goal's condition or, through a
  chain of preconditions, needed by a behaviour that serves one;
- a precondition nothing can make true: not in the initial state, no tag's propositions,
  no behaviour's add list and no sensed proposition of the world's objects (`X Found`,
  `Near X`, `Have X`, `Hand Empty`, …, `app.sim.perception`);
- map markers no object uses (those cells are plain floor);
- a map with no wall whose edge is drawn with `1` (no `0`): in a map `1` is floor
  (walls are `2` or `#`), so what was drawn as rooms is one open floor;
- a tag the wireless tag manager would reject, with its reason (a deliberately broken tag
  is a valid experiment, so this is a warning).

With ontologies (the scenario's and its tags', `app.agent.ontology`; unless the option
`ontology` is false) propositions and targets are compared as the robot would after
reading every tag: canonical, add lists expanded by is_a.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from app.agent.ontology import Ontology, OntologySpec
from app.agent.tags import TagBehaviour, WirelessTagManager
from app.agent.world_spec import WorldSpec
from app.engine.model import Precondition, mentioned, normalise, precondition_data
from app.scenarios.loader import ScenarioError, load_scenario
from app.scenarios.schema import entries as spec_entries
from app.sim.grid import parse_map
from app.sim.perception import sensed_vocabulary


@dataclass(frozen=True)
class _Behaviour:
    name: str
    where: str
    preconditions: tuple[Precondition, ...]
    add: tuple[str, ...]
    action: Any


@dataclass
class Report:
    """What `dbn validate` found in one scenario."""

    ref: str
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.errors

    def as_dict(self) -> dict[str, Any]:
        return {"file": self.ref, "ok": self.ok, "errors": self.errors, "warnings": self.warnings}


def validate(ref: str, overrides: Iterable[str] = ()) -> Report:
    """Load `ref` (errors) and read it for likely mistakes (warnings)."""
    report = Report(ref)
    try:
        spec = load_scenario(ref, overrides)
    except ScenarioError as error:
        report.errors += [f"{p}: {m}" if p else m for p, m in error.problems]
        return report
    except FileNotFoundError as error:
        report.errors.append(str(error))
        return report
    goals = [g.condition or g.name for g in spec.goals]
    behaviours = _entries(spec.behaviours, "behaviours", goals)
    possible = set(spec.state)
    objects: list[str] = []
    ontologies: list[OntologySpec] = [spec.ontology] if spec.ontology is not None else []
    if spec.world is not None:
        world = WorldSpec.model_validate(spec.world)
        objects = [o.name for o in world.objects] + [o.id for o in world.objects]
        possible.update(sensed_vocabulary(o.name for o in world.objects))
        report.warnings += _unused_markers(world)
        report.warnings += _ones_for_walls(world)
        tags = WirelessTagManager(world.max_tag_bytes)
        for i, entry in enumerate(world.objects):
            if entry.tag is None:
                continue
            tag, reason = tags.parse(entry.id, entry.tag)
            where = f"world.objects.{i}.tag"
            if tag is None:
                report.warnings.append(f"{where}: the robot would reject this tag: {reason}")
                continue
            goals += [g.condition or g.name for g in tag.goals]
            possible.update(tag.propositions)
            if tag.ontology is not None:
                ontologies.append(tag.ontology)
            behaviours += _entries(tag.behaviours, f"{where}.behaviours", goals)
    if ontologies and spec.options.as_dict().get("ontology", True):
        behaviours, goals, possible = _through(ontologies, behaviours, goals, possible, objects)
    if spec.links is None:
        report.warnings += _serving_no_goal(behaviours, goals)
        report.warnings += _never_true(behaviours, possible)
    if spec.world is not None:
        report.warnings += _missing_targets(behaviours, objects)
    return report


def _through(
    ontologies: list[OntologySpec],
    behaviours: list[_Behaviour],
    goals: list[str],
    possible: set[str],
    objects: list[str],
) -> tuple[list[_Behaviour], list[str], set[str]]:
    """Behaviours, goal conditions and possible propositions as the robot sees them once
    every ontology is merged (each entry taken as accepted)."""
    merged = Ontology()
    for spec in ontologies:
        merged.merge(spec, source=None)
    mapped = []
    for b in behaviours:
        action = b.action
        if isinstance(action, dict) and isinstance(action.get("target"), str):
            action = {**action, "target": merged.resolve_target(action["target"], objects)}
        mapped.append(
            _Behaviour(
                b.name,
                b.where,
                tuple(merged.canonical_entry(p) for p in b.preconditions),
                tuple(merged.expand(b.add)),
                action,
            )
        )
    return mapped, [merged.canonicalise(g) for g in goals], set(merged.expand(possible))


def _entries(entries: Iterable[Any], where: str, goals: list[str]) -> list[_Behaviour]:
    """Scenario or tag behaviour entries, those of their sub-networks too (each at its JSON
    path); sub-goals' conditions join `goals`, and a high-level behaviour with an empty add
    list adds its sub-goals' conditions (`app.agent.hierarchy`)."""
    out: list[_Behaviour] = []
    stack = [(entry, f"{where}.{i}") for i, entry in enumerate(entries)]
    while stack:
        b, path = stack.pop(0)
        add = tuple(b.add)
        action = b.action
        if action is not None and not isinstance(action, dict):
            action = action.model_dump(exclude_none=True)
        if b.network is not None:
            conditions = [g.condition or g.name for g in b.network.goals]
            goals += conditions
            add = add or tuple(conditions)
            stack += [
                (child, f"{path}.network.behaviours.{j}")
                for j, child in enumerate(b.network.behaviours)
            ]
        pre = b.entries() if isinstance(b, TagBehaviour) else tuple(spec_entries(b.preconditions))
        out.append(_Behaviour(b.name, path, pre, add, action))
    return out


def _unused_markers(world: WorldSpec) -> list[str]:
    used = {o.marker for o in world.objects if o.marker}
    parsed = parse_map(world.map_text(), used)
    unused = sorted(set(parsed.markers) - used)
    return [f"world.map: marker {m!r} marks an object no object uses (plain floor)" for m in unused]


def _ones_for_walls(world: WorldSpec) -> list[str]:
    rows = [line.replace(" ", "").replace("\t", "") for line in world.map_text().splitlines()]
    rows = [row for row in rows if row]
    if not rows or any(c in row for row in rows for c in "2#"):
        return []
    edge = rows[0] + rows[-1] + "".join(row[0] + row[-1] for row in rows)
    if "1" not in edge or set(edge) & {"0", "."}:
        return []
    return [
        "world.map: no wall anywhere, and the edge is drawn with 1: in a map 1 is floor (0 and 1 "
        "both), walls are 2 or # — the rooms drawn with 1 are one open floor"
    ]


def _serving_no_goal(behaviours: list[_Behaviour], goals: list[str]) -> list[str]:
    """Behaviours outside the backward closure from the goals' conditions."""
    needed = {normalise(g) for g in goals}
    serving: set[str] = set()
    changed = True
    while changed:
        changed = False
        for b in behaviours:
            if b.where not in serving and needed & {normalise(p) for p in b.add}:
                serving.add(b.where)
                needed |= {normalise(p) for p in mentioned(b.preconditions)}
                changed = True
    return [
        f"{b.where}: behaviour {b.name!r} serves no goal (nothing it adds leads to one)"
        for b in behaviours
        if b.where not in serving
    ]


def _never_true(behaviours: list[_Behaviour], possible: set[str]) -> list[str]:
    can_be_true = {normalise(p) for p in possible}
    for b in behaviours:
        can_be_true |= {normalise(p) for p in b.add}
    return [
        f"{b.where}: precondition {precondition_data(p)!r} of {b.name!r} can never become true"
        for b in behaviours
        for p in b.preconditions
        if not any(normalise(a) in can_be_true for a in mentioned((p,)))
    ]


def _missing_targets(behaviours: list[_Behaviour], objects: list[str]) -> list[str]:
    known = {normalise(o) for o in objects}
    out = []
    for b in behaviours:
        target = b.action.get("target") if isinstance(b.action, dict) else None
        if isinstance(target, str) and normalise(target) not in known:
            out.append(f"{b.where}.action: target {target!r} is no object of this world")
    return out
