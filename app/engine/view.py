"""The data types a spreading strategy needs, in one leaf module (no strategy imports).

`Parameters` (§2.2.4.2.4), `NetworkView` (the network of one world state, indexed),
`SpreadStep` (what one iteration returns) and `Spreader` (one iteration of a strategy).
`selection`, the strategies and `network` import them from here; only `network` imports
the strategies (`spreading.get_spreader`), so there is no import circle.
"""

from __future__ import annotations

import random
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Protocol

from app.engine.links import LinkTable
from app.engine.model import Behaviour, Goal, Link, WorldState, holds_all
from app.engine.vocabulary import LinkType


@dataclass(frozen=True)
class Parameters:
    """Global parameters of §2.2.4.2.4 (defaults: Maes 1989's example values).

    phi (φ) weights environment input and successor links, gamma (γ) goal input and
    predecessor links, delta (δ) protected-goal input and conflictor links; theta (θ)
    is the initial threshold and pi (π) the mean activation after normalisation.
    """

    phi: float = 20.0
    gamma: float = 70.0
    delta: float = 50.0
    theta: float = 45.0
    pi: float = 20.0
    threshold_decay: float = 0.1
    max_iterations: int = 100


LinkSource = Callable[[], tuple[tuple[Link, ...], LinkTable | None]]
"""Makes a view's links (and their `LinkTable`, when built from propositions) on demand."""

_Index = Mapping[LinkType, Mapping[str, tuple[Link, ...]]]


@dataclass(frozen=True)
class NetworkView:
    """What a spreading strategy sees: the network of one world state, indexed.

    The links are made on first use (`links`, `table`): a strategy that works on the
    arrays of `coefficients` (the numpy backend) never asks for them, and neither does
    a decision unless someone reads `Decision.links`. The per-type link indexes
    (`outgoing`, `incoming`) are likewise built on first use, and `memo` holds what a
    strategy computes once per view (e.g. its per-link coefficients).
    """

    behaviours: Mapping[str, Behaviour]
    goals: Mapping[str, Goal]
    state: WorldState
    executable: frozenset[str]
    order: tuple[str, ...]
    """Behaviour names in declaration order (the deterministic tie-break)."""
    link_source: LinkSource = field(repr=False, compare=False)
    arrays: Any = field(default=None, repr=False, compare=False)
    """The `coefficients.LinkPool` of the behaviours when the network was built from
    propositions with the numpy backend, else None."""
    explicit: bool = False
    """Whether the links were given explicitly (§4.2, §4.3) rather than made from lists."""
    memo: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)
    """Scratch space for strategies, keyed by a name of the strategy's choosing."""

    @classmethod
    def build(
        cls,
        behaviours: Sequence[Behaviour],
        goals: Sequence[Goal],
        state: WorldState,
        links: tuple[Link, ...],
        executable: Iterable[str] | None = None,
        *,
        table: LinkTable | None = None,
    ) -> NetworkView:
        """A view of links already made (explicit ones when `table` is None)."""
        if executable is None and table is not None:
            executable = table.executable
        elif executable is None:
            true = state.keys
            executable = (b.name for b in behaviours if holds_all(b, true))
        return cls(
            behaviours={b.name: b for b in behaviours},
            goals={g.name: g for g in goals},
            state=state,
            executable=frozenset(executable),
            order=tuple(b.name for b in behaviours),
            link_source=lambda: (links, table),
            explicit=table is None,
        )

    @cached_property
    def _made(self) -> tuple[tuple[Link, ...], LinkTable | None]:
        return self.link_source()

    @property
    def links(self) -> tuple[Link, ...]:
        """Every active link, goal-annotated (made on first use)."""
        return self._made[0]

    @property
    def table(self) -> LinkTable | None:
        """The links as a `LinkTable` when they were built from propositions, else None."""
        return self._made[1]

    @property
    def outgoing(self) -> _Index:
        """link type → source → the links of that type leaving it, in link order."""
        return self._indexes[0]

    @property
    def incoming(self) -> _Index:
        """link type → target → the links of that type entering it, in link order."""
        return self._indexes[1]

    @cached_property
    def _indexes(self) -> tuple[_Index, _Index]:
        out: dict[LinkType, dict[str, list[Link]]] = defaultdict(lambda: defaultdict(list))
        inc: dict[LinkType, dict[str, list[Link]]] = defaultdict(lambda: defaultdict(list))
        for link in self.links:
            out[link.type][link.source].append(link)
            inc[link.type][link.target].append(link)
        return (
            {t: {k: tuple(v) for k, v in d.items()} for t, d in out.items()},
            {t: {k: tuple(v) for k, v in d.items()} for t, d in inc.items()},
        )

    def out_links(self, link_type: LinkType, node: str) -> tuple[Link, ...]:
        """Links of `link_type` leaving `node`."""
        return self.outgoing.get(link_type, {}).get(node, ())

    def in_links(self, link_type: LinkType, node: str) -> tuple[Link, ...]:
        """Links of `link_type` entering `node`."""
        return self.incoming.get(link_type, {}).get(node, ())


Contributions = Mapping[str, Mapping[tuple[LinkType, str], float]]
"""behaviour → (link type, source node) → energy that link brought this iteration.

A plain dict does; a strategy may also return a mapping that works its entries out when
asked (see `app.engine.spreading.maes`), since a decision reads only the selected
behaviour's.
"""


@dataclass
class SpreadStep:
    """The result of one iteration of spreading."""

    activation: Mapping[str, float]
    """The new activation of every node the strategy keeps (all behaviours at least)."""
    contributions: Contributions = field(default_factory=dict)
    packet_totals: dict[str, float] | None = None
    """Total energy of the packets each behaviour holds (packets strategy only)."""


class Spreader(Protocol):
    """One iteration of a spreading strategy."""

    def __call__(
        self,
        view: NetworkView,
        activation: Mapping[str, float],
        params: Parameters,
        options: Mapping[str, Any],
        rng: random.Random,
    ) -> SpreadStep: ...
