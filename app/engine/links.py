"""Active links of a world state (§2.2.4.2) and their goal annotation (§4.1, figure 4-4).

A link is an object carrying its type, source, target, the proposition that made it and
the goals it contributes to, so the network can be drawn from the links alone (figure 4-3).

Direction convention: energy (or inhibition) flows from `source` to `target`.
- predecessor A → B: A needs X (false, X ∈ pre(A)) and B can supply it (X ∈ add(B));
- successor A → B: A is executable and supplies X (false) that B needs;
- conflictor A → B: A needs X (true) and B would delete it; A inhibits B;
- environment X → A, goal Y → A, protected goal Y → A.
No behaviour links to itself.
"""

from __future__ import annotations

import threading
from collections import OrderedDict, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from app.engine.annotation import (
    acyclic_goal_counts,
    annotate_active,
    annotate_goals,
    goals_by_behaviour,
    strongly_connected_components,
)
from app.engine.model import Behaviour, Goal, Link, WorldState, new_link
from app.engine.vocabulary import LinkType

__all__ = [
    "LINK_KINDS",
    "Link",
    "LinkFamilies",
    "LinkRows",
    "LinkTable",
    "PropositionIndex",
    "acyclic_goal_counts",
    "annotate_goals",
    "build_link_table",
    "build_links",
    "explicit_links",
    "goals_by_behaviour",
    "strongly_connected_components",
]

_BEHAVIOUR_LINKS = (LinkType.PREDECESSOR, LinkType.SUCCESSOR, LinkType.CONFLICTOR)


LINK_KINDS: tuple[LinkType, ...] = tuple(LinkType)
"""Link types by code, the codes of `LinkRows.kind`."""
_KIND = {t: i for i, t in enumerate(LINK_KINDS)}

_Segment = tuple[
    tuple[Link, ...], tuple[int, ...], tuple[int, ...], tuple[int, ...], tuple[int, ...]
]
"""Links of one type from one behaviour for one proposition: (links, kind codes, source
positions, target positions, fan-outs N), position i of each describing links[i]."""
_Precondition = tuple[str, Link, int, _Segment | None, _Segment | None]
"""(X, environment link X → A, N of it, conflictor segment, predecessor segment)."""
_Effect = tuple[str, _Segment]
"""(X, successor segment) for an added X that another behaviour needs."""


@dataclass(frozen=True)
class PropositionIndex:
    """Everything about the links of a set of behaviours that does not depend on the state.

    Which link joins which behaviours for which proposition, and its fan-out N, follow
    from the behaviours' lists alone; the state only decides which of these links are
    active (§2.2.4.2). So the index holds, per behaviour and proposition of its lists,
    the link objects themselves (immutable, not yet goal-annotated) with their numeric
    rows, and `build_link_table` only picks the active ones. A network that decides many
    times over the same behaviours builds it once (`BehaviourNetwork`).
    """

    behaviours: tuple[Behaviour, ...]
    names: tuple[str, ...]
    by_pre: Mapping[str, tuple[int, ...]]
    """Proposition (normalised) → positions of the behaviours needing it."""
    by_add: Mapping[str, tuple[int, ...]]
    by_del: Mapping[str, tuple[int, ...]]
    position: Mapping[str, int]
    """Behaviour name → its position (the last one, should two share a name)."""
    pre_count: tuple[int, ...]
    """#pre of each behaviour (distinct propositions), by position."""
    add_count: tuple[int, ...]
    delete_count: tuple[int, ...]
    preconditions: tuple[tuple[_Precondition, ...], ...]
    """Per behaviour A, per precondition X: the links A has when X is true (environment
    X → A, conflictor A → every other B deleting X) and when it is false (predecessor
    A → every other B adding X)."""
    effects: tuple[tuple[_Effect, ...], ...]
    """Per behaviour A, per added X: successor A → every other B needing X (active when
    A is executable and X false)."""
    pool_size: int = 0
    """How many link objects `preconditions` and `effects` hold."""
    helpers: tuple[tuple[tuple[str, tuple[int, ...]], ...], ...] = ()
    """Per behaviour A, per precondition X some other behaviour adds: (X, their positions),
    the predecessor links A has while X is false (for the goal walk of
    `annotation.annotate_active`)."""
    annotated: dict[frozenset[str], dict[int, Link]] = field(
        default_factory=dict, repr=False, compare=False
    )
    """Goal-annotated copies of pooled successor links: goals → id of the pooled link →
    copy, reused by later decisions that give the link the same goals; emptied when it
    outgrows the pool four times over."""
    annotated_spans: dict[frozenset[str], dict[int, tuple[list[Link], list[Link]]]] = field(
        default_factory=dict, repr=False, compare=False
    )
    """goals → behaviour position → (its active pooled links, the same annotated), reused
    when a later decision gives the behaviour the same links and goals; emptied when it
    holds four entries per behaviour."""

    @classmethod
    def of(cls, behaviours: Iterable[Behaviour]) -> PropositionIndex:
        behaviours = tuple(behaviours)
        lists: tuple[dict[str, list[int]], ...] = (
            defaultdict(list),
            defaultdict(list),
            defaultdict(list),
        )
        for i, b in enumerate(behaviours):
            for table, keys in zip(lists, (b.pre_keys, b.add_keys, b.delete_keys), strict=True):
                for key in keys:
                    table[key].append(i)
        by_pre, by_add, by_del = ({k: tuple(v) for k, v in t.items()} for t in lists)
        names = tuple(b.name for b in behaviours)
        empty: frozenset[str] = frozenset()

        def segment(
            link_type: LinkType, i: int, others: tuple[int, ...], label: str
        ) -> _Segment | None:
            kept = tuple(j for j in others if j != i)
            if not kept:
                return None
            n = len(kept)
            return (
                tuple(new_link(link_type, names[i], names[j], label, empty) for j in kept),
                (_KIND[link_type],) * n,
                (i,) * n,
                kept,
                (n,) * n,
            )

        preconditions = tuple(
            tuple(
                (
                    x,
                    new_link(LinkType.ENVIRONMENT, label, names[i], label, empty),
                    len(by_pre[x]),
                    segment(LinkType.CONFLICTOR, i, by_del.get(x, ()), label),
                    segment(LinkType.PREDECESSOR, i, by_add.get(x, ()), label),
                )
                for x, label in b.pre_items
            )
            for i, b in enumerate(behaviours)
        )
        effects = tuple(
            tuple(
                (x, seg)
                for x, label in b.add_items
                if (seg := segment(LinkType.SUCCESSOR, i, by_pre.get(x, ()), label))
            )
            for i, b in enumerate(behaviours)
        )
        pool_size = sum(
            1 + sum(len(seg[0]) for seg in entry[3:] if seg is not None)
            for entries in preconditions
            for entry in entries
        ) + sum(len(seg[0]) for entries in effects for _x, seg in entries)
        return cls(
            behaviours=behaviours,
            names=names,
            by_pre=by_pre,
            by_add=by_add,
            by_del=by_del,
            position={b.name: i for i, b in enumerate(behaviours)},
            pre_count=tuple(len(b.pre_keys) for b in behaviours),
            add_count=tuple(len(b.add_keys) for b in behaviours),
            delete_count=tuple(len(b.delete_keys) for b in behaviours),
            preconditions=preconditions,
            effects=effects,
            pool_size=pool_size,
            helpers=tuple(
                tuple((x, pre[3]) for x, _env, _n, _con, pre in entries if pre is not None)
                for entries in preconditions
            ),
        )

    @classmethod
    def shared(cls, behaviours: Sequence[Behaviour]) -> PropositionIndex:
        """The index of these very behaviour objects, made once for the last few such sets.

        A robot rebuilds its network every tick (§3.4) from the same stored behaviours,
        so the index, its links and its memo of annotated links outlive one
        `BehaviourNetwork`. Kept for the `_SHARED_SIZE` most recently used sets (an index
        holds its behaviours, so their identities cannot be reused while it is kept).
        """
        key = tuple(map(id, behaviours))
        with _SHARED_LOCK:
            index = _SHARED.get(key)
            if index is not None and index.matches(behaviours):
                _SHARED.move_to_end(key)
                return index
        index = cls.of(behaviours)
        with _SHARED_LOCK:
            _SHARED[key] = index
            _SHARED.move_to_end(key)
            while len(_SHARED) > _SHARED_SIZE:
                _SHARED.popitem(last=False)
        return index

    def matches(self, behaviours: Sequence[Behaviour]) -> bool:
        """Whether this index was made from these very behaviour objects, in this order."""
        if self.behaviours is behaviours:
            return True
        return len(self.behaviours) == len(behaviours) and all(
            a is b for a, b in zip(self.behaviours, behaviours, strict=True)
        )


_SHARED: OrderedDict[tuple[int, ...], PropositionIndex] = OrderedDict()
_SHARED_SIZE = 8
_SHARED_LOCK = threading.Lock()


def forget_shared_indexes() -> None:
    """Drop the indexes `PropositionIndex.shared` keeps (benchmarks time a cold start)."""
    with _SHARED_LOCK:
        _SHARED.clear()


@dataclass(frozen=True)
class LinkRows:
    """One family of links as a synchronous spreading step uses them: a struct of arrays.

    Entry i of every list describes `links[i]`: its kind (position in `LINK_KINDS`),
    source and target (node numbers of whoever fills the rows) and fan-out N. The lists
    are filled only through `add` and `extend`, so they always stay the same length.
    """

    links: list[Link] = field(default_factory=list)
    kind: list[int] = field(default_factory=list)
    source: list[int] = field(default_factory=list)
    target: list[int] = field(default_factory=list)
    fan: list[int] = field(default_factory=list)

    def add(self, link: Link, kind: int, source: int, target: int, fan: int) -> None:
        self.links.append(link)
        self.kind.append(kind)
        self.source.append(source)
        self.target.append(target)
        self.fan.append(fan)

    def extend(self, segment: _Segment) -> None:
        """Append a `PropositionIndex` segment (links, kinds, sources, targets, fans)."""
        links, kinds, sources, targets, fans = segment
        self.links.extend(links)
        self.kind.extend(kinds)
        self.source.extend(sources)
        self.target.extend(targets)
        self.fan.extend(fans)

    def __len__(self) -> int:
        return len(self.links)


@dataclass(frozen=True)
class LinkFamilies:
    """Links grouped as a synchronous spreading step uses them, one `LinkRows` each.

    `inputs`: environment, goal and protected-goal links (source unused, -1);
    `spread`: predecessor and successor links; `conflict`: conflictor links.
    `LinkTable` is these families as `build_link_table` makes them; `coefficients`
    fills them from explicitly given links too.
    """

    inputs: LinkRows = field(default_factory=LinkRows)
    spread: LinkRows = field(default_factory=LinkRows)
    conflict: LinkRows = field(default_factory=LinkRows)

    def __len__(self) -> int:
        return len(self.inputs) + len(self.spread) + len(self.conflict)


@dataclass(frozen=True, kw_only=True)
class LinkTable(LinkFamilies):
    """The links of `build_link_table` grouped as a synchronous spreading step uses them.

    The `LinkFamilies` of those links, behaviours numbered by their position in
    `index.behaviours`. All of it comes from the index for free, so strategies that do
    arithmetic over every link (`spreading.maes`) need no look-ups of their own. The
    family's link objects name each link's type, source, target and proposition; their
    `goals` may be left unannotated (the annotated links are `build_link_table`'s first
    result).
    """

    index: PropositionIndex
    executable: frozenset[str] = frozenset()
    """The behaviours whose preconditions are all true (§2.2.4.2.3)."""


def build_links(
    behaviours: Sequence[Behaviour],
    goals: Sequence[Goal],
    state: WorldState,
    index: PropositionIndex | None = None,
) -> tuple[Link, ...]:
    """Every active link of `state` by the six definitions of §2.2.4.2, goal-annotated.

    One link per (type, source, target, proposition), in a fixed order: for each
    behaviour A in turn, per precondition its environment and conflictor links (true) or
    predecessor links (false), then its successor links (A executable); then the goal
    and protected-goal links of each goal. `index` (`PropositionIndex.of(behaviours)`)
    may be passed when it is already known. Behaviour names are taken to be unique
    (`BehaviourNetwork` checks this).

    Cost is linear in the number of active links: the state-independent part (which
    behaviours a proposition joins, the link objects themselves) is the index's, the
    goals of figure 4-4 are then worked out from the active predecessor links
    (`annotation.annotate_active`, the closed form of `goals_by_behaviour`) and only
    the links that carry goals are replaced, by copies with them (kept by the index
    for later decisions that give the same link the same goals). The result equals
    ``annotate_goals`` applied to the unannotated links.
    """
    return build_link_table(behaviours, goals, state, index)[0]


def build_link_table(
    behaviours: Sequence[Behaviour],
    goals: Sequence[Goal],
    state: WorldState,
    index: PropositionIndex | None = None,
) -> tuple[tuple[Link, ...], LinkTable]:
    """`build_links` and the same links as a `LinkTable`."""
    if index is None or not index.matches(behaviours):
        index = PropositionIndex.of(behaviours)
    true = state.keys
    links: list[Link] = []
    inputs, spread, conflict = LinkRows(), LinkRows(), LinkRows()
    keep, add_links = links.append, links.extend
    environment_kind = _KIND[LinkType.ENVIRONMENT]
    starts: list[int] = []  # where each behaviour's links begin in `links`
    successor_runs: list[tuple[int, tuple[int, ...]]] = []  # (start, target positions)
    runnable: list[int] = []  # positions of the executable behaviours
    effects = index.effects
    for i, entries in enumerate(index.preconditions):
        starts.append(len(links))
        executable = True
        for x, environment, sharing, conflictors, predecessors in entries:
            if x in true:
                keep(environment)
                inputs.add(environment, environment_kind, -1, i, sharing)
                if conflictors is not None:
                    add_links(conflictors[0])
                    conflict.extend(conflictors)
            else:
                executable = False
                if predecessors is not None:
                    add_links(predecessors[0])
                    spread.extend(predecessors)
        if executable:
            runnable.append(i)
            for x, successors in effects[i]:
                if x not in true:
                    successor_runs.append((len(links), successors[3]))
                    add_links(successors[0])
                    spread.extend(successors)
    starts.append(len(links))
    seeds: dict[str, tuple[int, ...]] = {}
    for g in goals:
        if not g.takes_part:
            continue
        own = frozenset((g.name,))
        protected = g.key in true
        link_type = LinkType.PROTECTED_GOAL if protected else LinkType.GOAL
        kind = _KIND[link_type]
        receivers = (index.by_del if protected else index.by_add).get(g.key, ())
        for j in receivers:
            link = new_link(link_type, g.name, index.names[j], g.condition, own)
            keep(link)
            inputs.add(link, kind, -1, j, len(receivers))
        if receivers and not protected:
            seeds[g.name] = seeds.get(g.name, ()) + receivers
    if seeds:
        annotate_active(links, starts, seeds, index=index, true=true, successor_runs=successor_runs)
    table = LinkTable(
        index=index,
        inputs=inputs,
        spread=spread,
        conflict=conflict,
        executable=frozenset([index.names[i] for i in runnable]),
    )
    return tuple(links), table


def explicit_links(spec: Iterable[tuple[LinkType, str, str]]) -> tuple[Link, ...]:
    """Links given directly between named nodes (the abstract networks of §4.2, §4.3)."""
    return annotate_goals([Link(t, s, d) for t, s, d in spec])


def behaviour_link_types() -> tuple[LinkType, ...]:
    """The link types between two behaviours."""
    return _BEHAVIOUR_LINKS
