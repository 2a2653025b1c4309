"""The environment manager (§3.3): the world state the behaviour network sees.

The world state has two kinds of proposition (DESIGN.md):
- **sensed** ones (`Near Eggs`, `Eggs Found`, `Hand Empty`, `Unexplored`, ...) are derived
  every tick from the simulator and the robot's memory map (`app.sim.perception`);
- **internal** ones (`Oven On`, `Mixed`, `Need Sugar`, ...) change only through the add
  and delete lists of behaviours that were executed successfully. A tag gives its
  object's initial internal propositions; restarting a goal restores them.

Add and delete entries that name a sensed proposition are not applied: the senses decide
those (`Go to Sugar` adds `Near Sugar` by moving the robot next to the sugar). A sensed
proposition listed in a scenario's initial `state` is ignored for the same reason.

With an ontology (`app.agent.ontology`, `set_ontology`) every proposition is kept in its
canonical form, and the world state is expanded with the broader propositions of is_a
("Have Mug" brings "Have Container"); those derived ones count as sensed when they come
from a sensed one, so no behaviour's add list makes them true on its own.

Graded observations (option `graded`, §6.5.2, Dorer's extended behaviour networks):
`graded_state` adds, for every remembered object X on the floor that the robot is not
next to, the degree of `Near X`

    d(Near X) = max(0, 1 − w(X) / D)                                        (G-1)

with w(X) the robot's walk (breadth-first steps on its memory map) to a cell next to X
and D the map's longest shortest path (`progress.longest_path_estimate`). d < 1 always
(w ≥ 1), so `Near X` stays false for executability and links; only its environment
input is scaled, φ·d/(N·M) (`engine.links`). An object with no known path gets 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from app.agent.ontology import Ontology
from app.engine.model import WorldState, labelled, normalise
from app.sim.grid import Cell, neighbours4
from app.sim.perception import near, sensed_propositions, sensed_vocabulary
from app.sim.world import State


class EnvironmentManager:
    """Derives sensed propositions and keeps the internal ones."""

    def __init__(self, object_names: Iterable[str], internal: Iterable[str] = ()) -> None:
        self._vocabulary = sensed_vocabulary(object_names)
        self._sensed = frozenset(normalise(p) for p in self._vocabulary)
        self.internal: dict[str, str] = {}
        """Normalised key → display spelling of every true internal proposition."""
        self.ontology: Ontology | None = None
        self.add_initial(internal)

    def set_ontology(self, ontology: Ontology | None) -> None:
        """Use `ontology` from now on: the sensed vocabulary and the true internal
        propositions are mapped to canonical forms (idempotent; call again after a merge)."""
        self.ontology = ontology if ontology else None
        vocabulary = self.ontology.expand(self._vocabulary) if self.ontology is not None else []
        self._sensed = frozenset(normalise(p) for p in [*self._vocabulary, *vocabulary])
        if self.ontology is not None:
            internal = list(self.internal.values())
            self.internal = {}
            self._make_true(internal)

    @property
    def vocabulary(self) -> list[str]:
        """Every proposition the senses decide, as the simulator names them."""
        return list(self._vocabulary)

    def is_sensed(self, proposition: str) -> bool:
        return normalise(proposition) in self._sensed

    def sensed(self, state: State) -> list[str]:
        return sensed_propositions(state)

    def world_state(self, state: State) -> WorldState:
        """Sensed propositions of `state` together with the true internal ones (canonical
        and expanded by is_a when there is an ontology)."""
        true = [*self.sensed(state), *self.internal.values()]
        if self.ontology is not None:
            return WorldState(self.ontology.expand(true))
        return WorldState(true)

    def graded_state(
        self, world: WorldState, state: State, walks: Mapping[Cell, int], longest: int
    ) -> WorldState:
        """`world` with the degrees (G-1) of `Near X`; `walks` maps a cell to the robot's
        walk to it (`grid.bfs_distances` from the robot on its memory map)."""
        if longest <= 0:
            return world
        known = dict(state.known)
        degrees: dict[str, float] = {}
        for obj in state.objects:
            cell = known.get(obj.id)
            if not obj.on_floor or cell is None or obj.id in state.near:
                continue
            steps = [walks[n] for n in neighbours4(cell) if n in walks]
            if steps:
                d = 1.0 - max(1, min(steps)) / longest
                if d > 0:
                    degrees[near(obj.name)] = d
        if not degrees:
            return world
        return WorldState(world.values(), degrees)

    def apply(self, add: Iterable[str], delete: Iterable[str]) -> tuple[list[str], list[str]]:
        """Apply an executed behaviour's lists to the internal propositions (STRIPS order:
        delete, then add). Returns what became true and what became false."""
        before = dict(self.internal)
        for key, _shown in self._internal(delete):
            self.internal.pop(key, None)
        self._make_true(add)
        return self._changes(before)

    def add_initial(self, propositions: Iterable[str]) -> list[str]:
        """Make an object's initial propositions true (when its tag is first read)."""
        before = dict(self.internal)
        self._make_true(propositions)
        return self._changes(before)[0]

    def restore(self, owned: Iterable[str], initial: Iterable[str]) -> tuple[list[str], list[str]]:
        """Set every `owned` internal proposition to its initial value (restart, §5.1.3):
        true if it is in `initial`, false otherwise."""
        before = dict(self.internal)
        start = {key for key, _shown in self._internal(initial)}
        for key, _shown in self._internal(owned):
            if key not in start:
                self.internal.pop(key, None)
        self._make_true(initial)
        return self._changes(before)

    def _internal(self, propositions: Iterable[str]) -> list[tuple[str, str]]:
        """(key, display spelling) of the propositions that are not sensed (canonical)."""
        if self.ontology is not None:
            propositions = [self.ontology.canonicalise(p) for p in propositions]
        return [(k, shown) for k, shown in labelled(propositions) if k not in self._sensed]

    def _make_true(self, propositions: Iterable[str]) -> None:
        for key, shown in self._internal(propositions):
            self.internal.setdefault(key, shown)

    def _changes(self, before: dict[str, str]) -> tuple[list[str], list[str]]:
        made_true = [v for k, v in self.internal.items() if k not in before]
        made_false = [v for k, v in before.items() if k not in self.internal]
        return made_true, made_false
