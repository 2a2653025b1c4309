"""Propositions, behaviours, goals, the world state (§2.2.4.2.1) and links (§2.2.4.2).

Propositions are plain strings compared after normalisation: white space collapsed
and case folded, so that "Near  eggs" and "near Eggs" name the same fact. Each object
keeps the spelling it was given for display.

A precondition entry is a proposition or an OR entry, `AnyOf` (``{"any": ["Have Key",
"Have Code"]}`` in JSON, §6.5.2, §7.3.3), which holds when one of its alternatives is
true. A world state may also hold propositions to a degree in (0, 1) (graded
observations, Dorer's extended behaviour networks): such a proposition is false for
executability and for every link rule, and only scales its environment input
(`WorldState.degree`).
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from app.engine.vocabulary import GoalStatus, LinkType


@lru_cache(maxsize=1 << 16)
def normalise(proposition: str) -> str:
    """Canonical key of a proposition: collapsed white space, case folded.

    Interned, so that the keys of a state and those of a behaviour set compare by
    identity in the dictionary look-ups of a decision (`arrays.LinkPool.activate`); and
    remembered for the last 65 536 spellings, since an agent's tick normalises the same
    few hundred propositions again and again (its symbolic model, its world state).
    """
    return sys.intern(" ".join(proposition.split()).casefold())


def _keys(propositions: Iterable[str]) -> frozenset[str]:
    return frozenset(normalise(p) for p in propositions)


MAX_ALTERNATIVES = 8
"""Most alternatives an OR entry may list (tags and scenarios are validated against it)."""


@dataclass(frozen=True)
class AnyOf:
    """An OR precondition entry: holds when at least one alternative is true (§7.3.3)."""

    alternatives: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "alternatives", tuple(self.alternatives))

    def as_data(self) -> dict[str, list[str]]:
        """The JSON form, ``{"any": [...]}``."""
        return {"any": list(self.alternatives)}


Precondition = str | AnyOf
"""One entry of a behaviour's precondition list."""


def as_precondition(entry: object) -> Precondition:
    """A precondition entry from its JSON form: a string, ``{"any": [..]}`` or an `AnyOf`."""
    if isinstance(entry, str | AnyOf):
        return entry
    if isinstance(entry, Mapping) and set(entry) == {"any"}:
        alternatives = entry["any"]
        if isinstance(alternatives, list | tuple) and all(isinstance(a, str) for a in alternatives):
            return AnyOf(tuple(alternatives))
    raise ValueError(f'a precondition is a proposition or {{"any": [propositions]}}, got {entry!r}')


def precondition_data(entry: Precondition) -> str | dict[str, list[str]]:
    """The JSON form of one precondition entry."""
    return entry if isinstance(entry, str) else entry.as_data()


def mentioned(preconditions: Iterable[Precondition]) -> list[str]:
    """Every proposition the entries name, alternatives flattened, in order."""
    out: list[str] = []
    for entry in preconditions:
        out.extend((entry,) if isinstance(entry, str) else entry.alternatives)
    return out


def _entries(preconditions: tuple[Precondition, ...]) -> tuple[frozenset[str], ...]:
    """The entries as sets of normalised keys, one per distinct entry.

    A plain proposition is a one-key entry (listed twice, once). An OR entry of one
    distinct alternative is that plain proposition; one with an alternative that is also
    a plain precondition is implied by it and dropped (A ∧ (A ∨ B) = A); two equal OR
    entries are one. An alternative shared by two different OR entries is an error: each
    proposition belongs to one entry, so each link has one entry (`links`).
    """
    plain = {normalise(e) for e in preconditions if isinstance(e, str)}
    plain |= {
        normalise(e.alternatives[0])
        for e in preconditions
        if isinstance(e, AnyOf) and len({normalise(a) for a in e.alternatives}) == 1
    }
    out: list[frozenset[str]] = []
    owner: dict[str, frozenset[str]] = {}
    for e in preconditions:
        named = (e,) if isinstance(e, str) else e.alternatives
        entry = frozenset(normalise(a) for a in named)
        if not entry:
            raise ValueError("an OR precondition needs at least one alternative")
        if len(entry) > 1 and entry & plain:
            continue
        if entry in out:
            continue
        for key in entry:
            if key in owner:
                raise ValueError(f"proposition {key!r} appears in two precondition entries")
            owner[key] = entry
        out.append(entry)
    return tuple(out)


def labelled(propositions: Iterable[str]) -> tuple[tuple[str, str], ...]:
    """(key, display spelling) pairs in first-seen order, duplicates dropped.

    Iterating these instead of a frozenset keeps link order independent of hash seeds.
    """
    seen: dict[str, str] = {}
    for p in propositions:
        seen.setdefault(normalise(p), " ".join(p.split()))
    return tuple(seen.items())


@dataclass(frozen=True)
class Behaviour:
    """A competence module: preconditions, add list, delete list and an optional action.

    `action` is plain data the simulator understands (for example
    ``{"type": "go_to", "target": "Eggs"}``); the engine never interprets it.
    """

    name: str
    preconditions: tuple[Precondition, ...] = ()
    add: tuple[str, ...] = ()
    delete: tuple[str, ...] = ()
    action: Mapping[str, Any] | None = None
    pre_keys: frozenset[str] = field(init=False, repr=False, compare=False)
    add_keys: frozenset[str] = field(init=False, repr=False, compare=False)
    delete_keys: frozenset[str] = field(init=False, repr=False, compare=False)
    pre_items: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)
    add_items: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)
    delete_items: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)
    pre_entries: tuple[frozenset[str], ...] = field(init=False, repr=False, compare=False)
    """The precondition entries as key sets (a plain proposition: one key), see `_entries`."""
    pre_entry: tuple[int, ...] = field(init=False, repr=False, compare=False)
    """Per `pre_items` row, the position of its entry in `pre_entries`."""
    alternatives: bool = field(init=False, repr=False, compare=False)
    """Whether some entry has two or more alternatives (an OR entry)."""

    def __post_init__(self) -> None:
        entries_given = tuple(as_precondition(e) for e in self.preconditions)
        object.__setattr__(self, "preconditions", entries_given)
        object.__setattr__(self, "add", tuple(self.add))
        object.__setattr__(self, "delete", tuple(self.delete))
        entries = _entries(entries_given)
        entry_of = {key: i for i, entry in enumerate(entries) for key in entry}
        items = tuple((k, v) for k, v in labelled(mentioned(entries_given)) if k in entry_of)
        object.__setattr__(self, "pre_entries", entries)
        object.__setattr__(self, "pre_entry", tuple(entry_of[k] for k, _v in items))
        object.__setattr__(self, "alternatives", any(len(e) > 1 for e in entries))
        object.__setattr__(self, "pre_keys", frozenset(entry_of))
        object.__setattr__(self, "add_keys", _keys(self.add))
        object.__setattr__(self, "delete_keys", _keys(self.delete))
        object.__setattr__(self, "pre_items", items)
        object.__setattr__(self, "add_items", labelled(self.add))
        object.__setattr__(self, "delete_items", labelled(self.delete))

    def is_executable(self, state: WorldState) -> bool:
        """Executable when every precondition entry holds (§2.2.4.2.3): a proposition
        when it is true, an OR entry when one of its alternatives is."""
        return holds_all(self, state.keys)

    def precondition_data(self) -> list[str | dict[str, list[str]]]:
        """The precondition list in its JSON form (``{"any": [...]}`` for OR entries)."""
        return [precondition_data(e) for e in self.preconditions]

    @property
    def precondition_names(self) -> list[str]:
        """Every proposition the preconditions name, alternatives flattened."""
        return mentioned(self.preconditions)


def holds_all(behaviour: Behaviour, true: frozenset[str] | set[str]) -> bool:
    """Whether every precondition entry of `behaviour` holds among the keys `true`."""
    if not behaviour.alternatives:
        return behaviour.pre_keys <= true
    return all(not entry.isdisjoint(true) for entry in behaviour.pre_entries)


def live_alternatives(behaviour: Behaviour, proposition: str, state: WorldState) -> int:
    """t(e) of (OR-2) in `links`: how many alternatives of the entry holding `proposition`
    give environment input in `state` (true or partly true); at least 1."""
    key = normalise(proposition)
    if not behaviour.alternatives and not state.degrees:
        return 1
    for entry in behaviour.pre_entries:
        if key in entry:
            return max(1, sum(1 for k in entry if state.degree(k) > 0))
    return 1


def unmet_entries(behaviour: Behaviour, true: frozenset[str] | set[str]) -> list[frozenset[str]]:
    """The precondition entries of `behaviour` that do not hold among the keys `true`."""
    return [entry for entry in behaviour.pre_entries if entry.isdisjoint(true)]


@dataclass(frozen=True)
class Goal:
    """A goal: the proposition it wants true, a motivation ≥ 0 and a status.

    Only `active` goals with motivation > 0 inject energy.
    """

    name: str
    condition: str = ""
    motivation: float = 1.0
    status: GoalStatus = GoalStatus.ACTIVE
    key: str = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.condition:
            object.__setattr__(self, "condition", self.name)
        if not self.motivation >= 0:
            raise ValueError(f"goal {self.name!r}: motivation must be >= 0, got {self.motivation}")
        object.__setattr__(self, "key", normalise(self.condition))

    @property
    def takes_part(self) -> bool:
        """Whether the goal injects energy: active and motivated."""
        return self.status is GoalStatus.ACTIVE and self.motivation > 0


class WorldState(Mapping[str, str]):
    """The set of true propositions, keyed by normalised form, valued by display spelling.

    Optionally also propositions that hold to a degree d in (0, 1) (`degrees`, graded
    observations): they are not true (not in `keys`, not iterated), so executability and
    every link rule see them as false, as in the binary network; only the environment
    input they give is d times a true proposition's (`degree`). Immutable; `apply`
    returns a new state (without degrees: they are sensed afresh every tick).
    """

    __slots__ = ("_degrees", "_keys", "_props")

    def __init__(
        self, propositions: Iterable[str] = (), degrees: Mapping[str, float] | None = None
    ) -> None:
        props: dict[str, str] = {}
        for p in propositions:
            props.setdefault(normalise(p), " ".join(p.split()))
        self._props = props
        self._keys = frozenset(props)
        partial: dict[str, float] = {}
        for p, d in (degrees or {}).items():
            key = normalise(p)
            if key in props or not 0.0 < d:
                continue
            if d >= 1.0:
                raise ValueError(f"degree of {p!r} must be < 1 (a true proposition), got {d}")
            partial[key] = float(d)
        self._degrees = partial

    @property
    def keys(self) -> frozenset[str]:  # type: ignore[override]
        """The normalised keys of the true propositions (computed once, the state is immutable)."""
        return self._keys

    @property
    def degrees(self) -> Mapping[str, float]:
        """Normalised key → degree in (0, 1) of the partly true propositions."""
        return self._degrees

    def degree(self, proposition: str) -> float:
        """1 for a true proposition, its degree for a partly true one, else 0."""
        key = normalise(proposition)
        if key in self._keys:
            return 1.0
        return self._degrees.get(key, 0.0)

    def __getitem__(self, key: str) -> str:
        return self._props[normalise(key)]

    def __iter__(self) -> Iterator[str]:
        return iter(self._props)

    def __len__(self) -> int:
        return len(self._props)

    def __contains__(self, proposition: object) -> bool:
        return isinstance(proposition, str) and normalise(proposition) in self._props

    def __eq__(self, other: object) -> bool:
        if isinstance(other, WorldState):
            return self._keys == other._keys and self._degrees == other._degrees
        return NotImplemented

    def __hash__(self) -> int:
        if self._degrees:
            return hash((self._keys, frozenset(self._degrees.items())))
        return hash(self._keys)

    def __repr__(self) -> str:
        return f"WorldState({sorted(self._props.values())!r})"

    def names(self) -> list[str]:
        """Display spellings of the true propositions, sorted case-insensitively."""
        return sorted(self._props.values(), key=str.casefold)

    def apply(self, add: Iterable[str], delete: Iterable[str]) -> WorldState:
        """State after an action: S' = (S − delete) ∪ add (STRIPS semantics)."""
        deleted = _keys(delete)
        kept = [v for k, v in self._props.items() if k not in deleted]
        return WorldState([*kept, *add])

    def with_(self, *propositions: str) -> WorldState:
        """This state with the given propositions made true."""
        return WorldState([*self._props.values(), *propositions])

    def without(self, *propositions: str) -> WorldState:
        """This state with the given propositions made false."""
        return self.apply((), propositions)


@dataclass(frozen=True, slots=True)
class Link:
    """One active link. `proposition` is None for explicitly given links (§4.2, §4.3).

    Energy (or inhibition) flows from `source` to `target`; `goals` are the goals the
    link contributes to (figure 4-4).
    """

    type: LinkType
    source: str
    target: str
    proposition: str | None = None
    goals: frozenset[str] = field(default=frozenset(), compare=False)

    @property
    def excitatory(self) -> bool:
        """Conflictor and protected-goal links inhibit; every other type excites."""
        return self.type not in (LinkType.CONFLICTOR, LinkType.PROTECTED_GOAL)

    def as_dict(self) -> dict[str, object]:
        """Plain data for JSON output."""
        return {
            "type": self.type.value,
            "source": self.source,
            "target": self.target,
            "proposition": self.proposition,
            "goals": sorted(self.goals),
        }


_SET_SLOTS = tuple(
    getattr(Link, name).__set__ for name in ("type", "source", "target", "proposition", "goals")
)


def new_link(
    link_type: LinkType, source: str, target: str, proposition: str | None, goals: frozenset[str]
) -> Link:
    """A `Link` made through its slot descriptors, without the frozen dataclass `__init__`.

    The same object as ``Link(...)`` (whose `__init__` validates nothing) at half the
    cost; the engine makes tens of thousands of them for large networks (benchmarks/).
    """
    link = object.__new__(Link)
    set_type, set_source, set_target, set_proposition, set_goals = _SET_SLOTS
    set_type(link, link_type)
    set_source(link, source)
    set_target(link, target)
    set_proposition(link, proposition)
    set_goals(link, goals)
    return link
