"""Propositions, behaviours, goals, the world state (§2.2.4.2.1) and links (§2.2.4.2).

Propositions are plain strings compared after normalisation: white space collapsed
and case folded, so that "Near  eggs" and "near Eggs" name the same fact. Each object
keeps the spelling it was given for display.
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
    preconditions: tuple[str, ...] = ()
    add: tuple[str, ...] = ()
    delete: tuple[str, ...] = ()
    action: Mapping[str, Any] | None = None
    pre_keys: frozenset[str] = field(init=False, repr=False, compare=False)
    add_keys: frozenset[str] = field(init=False, repr=False, compare=False)
    delete_keys: frozenset[str] = field(init=False, repr=False, compare=False)
    pre_items: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)
    add_items: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)
    delete_items: tuple[tuple[str, str], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "preconditions", tuple(self.preconditions))
        object.__setattr__(self, "add", tuple(self.add))
        object.__setattr__(self, "delete", tuple(self.delete))
        object.__setattr__(self, "pre_keys", _keys(self.preconditions))
        object.__setattr__(self, "add_keys", _keys(self.add))
        object.__setattr__(self, "delete_keys", _keys(self.delete))
        object.__setattr__(self, "pre_items", labelled(self.preconditions))
        object.__setattr__(self, "add_items", labelled(self.add))
        object.__setattr__(self, "delete_items", labelled(self.delete))

    def is_executable(self, state: WorldState) -> bool:
        """Executable when every precondition is true (§2.2.4.2.3)."""
        return self.pre_keys <= state.keys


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

    Immutable; `apply` returns a new state.
    """

    __slots__ = ("_keys", "_props")

    def __init__(self, propositions: Iterable[str] = ()) -> None:
        props: dict[str, str] = {}
        for p in propositions:
            props.setdefault(normalise(p), " ".join(p.split()))
        self._props = props
        self._keys = frozenset(props)

    @property
    def keys(self) -> frozenset[str]:  # type: ignore[override]
        """The normalised keys of the true propositions (computed once, the state is immutable)."""
        return self._keys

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
            return self._keys == other._keys
        return NotImplemented

    def __hash__(self) -> int:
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
