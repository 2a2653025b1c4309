"""Active links of a world state (§2.2.4.2) and their goal annotation (§4.1, figure 4-4).

A link is an object carrying its type, source, target, the proposition that made it and
the goals it contributes to, so the network can be drawn from the links alone (figure 4-3).

Direction convention: energy (or inhibition) flows from `source` to `target`.
- predecessor A → B: A needs X (false, X ∈ pre(A)) and B can supply it (X ∈ add(B));
- successor A → B: A is executable and supplies X (false) that B needs;
- conflictor A → B: A needs X (true) and B would delete it; A inhibits B;
- environment X → A, goal Y → A, protected goal Y → A.
No behaviour links to itself.

OR preconditions (§6.5.2, §7.3.3; `model.AnyOf`). Links are made per alternative X of an
entry e of A exactly as for a plain precondition X, with the entry deciding activity:
environment X → A and conflictor A → B for each true alternative X; predecessor A → B
and successor B → A for an alternative X only while e does not hold (no alternative
true: a maker of X cannot help A once another alternative is true). The energy split is
carried by N, the fan-out each link is divided by (`LinkRows.fan`):

    predecessor A → B for X ∈ e:        N = k(e) · #A(X)            (OR-1)
    environment X → A, conflictor A → B: N = t(e) · N(X)             (OR-2)
    successor B → A for X ∈ e:          N = #C(X), unchanged         (OR-3)

with k(e) the entry's number of alternatives, t(e) the number of its alternatives that
give environment input now (true, or partly true under graded observations), #A(X) the
other behaviours adding X and N(X) the usual fan-out. So an entry weighs what one plain
precondition weighs: A's backward energy for e is divided among its k alternatives (Maes'
division by #A(p), the number of behaviours achieving p, becomes a division by k(e)·#A(X)),
a holding entry feeds and protects A as one true precondition does, and a maker of any
alternative gets the full successor share (it satisfies the whole entry). M, A's number of
preconditions (Maes' #c(A)), counts entries, not alternatives. For a plain precondition
k = t = 1: the rules are the binary network's.

Graded observations: a proposition X that is only partly true (`WorldState.degree` in
(0, 1)) is false for every rule above and also gets its environment link X → A, whose
input the strategies multiply by the degree.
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
_Guards = tuple[frozenset[str] | None, ...]
"""Per target of a successor segment, its OR entry holding X (None: X is a plain
precondition of it); the link is active only while that entry does not hold."""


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
    helpers: tuple[tuple[tuple[str, tuple[int, ...], frozenset[str] | None], ...], ...] = ()
    """Per behaviour A, per precondition X some other behaviour adds: (X, their positions,
    X's OR entry or None), the predecessor links A has while X is false and its entry does
    not hold (for the goal walk of `annotation.annotate_active`)."""
    entries: tuple[tuple[frozenset[str], ...] | None, ...] = ()
    """Per behaviour, its precondition entries when one is an OR entry, else None."""
    guards: tuple[tuple[_Guards | None, ...], ...] = ()
    """Per behaviour, per entry of `effects`: the `_Guards` of the segment's targets, or
    None when X is a plain precondition of every target."""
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
            link_type: LinkType, i: int, others: tuple[int, ...], label: str, k: int = 1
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
                (k * n,) * n,
            )

        def entry_of(b: Behaviour, x: str) -> frozenset[str]:
            return b.pre_entries[b.pre_entry[[k for k, _label in b.pre_items].index(x)]]

        def or_entry(b: Behaviour, x: str) -> frozenset[str] | None:
            if not b.alternatives:
                return None
            entry = entry_of(b, x)
            return entry if len(entry) > 1 else None

        def alternatives(b: Behaviour, x: str) -> int:
            entry = or_entry(b, x)
            return 1 if entry is None else len(entry)

        preconditions = tuple(
            tuple(
                (
                    x,
                    new_link(LinkType.ENVIRONMENT, label, names[i], label, empty),
                    len(by_pre[x]),
                    segment(LinkType.CONFLICTOR, i, by_del.get(x, ()), label),
                    segment(LinkType.PREDECESSOR, i, by_add.get(x, ()), label, alternatives(b, x)),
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
        guards = tuple(
            tuple(
                None
                if not any(behaviours[j].alternatives for j in seg[3])
                else tuple(or_entry(behaviours[j], x) for j in seg[3])
                for x, seg in entries
            )
            for entries in effects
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
            pre_count=tuple(len(b.pre_entries) for b in behaviours),
            add_count=tuple(len(b.add_keys) for b in behaviours),
            delete_count=tuple(len(b.delete_keys) for b in behaviours),
            preconditions=preconditions,
            effects=effects,
            pool_size=pool_size,
            helpers=tuple(
                tuple(
                    (x, pre[3], or_entry(b, x))
                    for x, _env, _n, _con, pre in entries
                    if pre is not None
                )
                for b, entries in zip(behaviours, preconditions, strict=True)
            ),
            entries=tuple(b.pre_entries if b.alternatives else None for b in behaviours),
            guards=guards,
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
    """The behaviours whose precondition entries all hold (§2.2.4.2.3)."""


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
    partial = state.degrees
    links: list[Link] = []
    inputs, spread, conflict = LinkRows(), LinkRows(), LinkRows()
    keep, add_links = links.append, links.extend
    environment_kind = _KIND[LinkType.ENVIRONMENT]
    starts: list[int] = []  # where each behaviour's links begin in `links`
    successor_runs: list[tuple[int, tuple[int, ...]]] = []  # (start, target positions)
    runnable: list[int] = []  # positions of the executable behaviours
    effects, guards = index.effects, index.guards
    for i, entries in enumerate(index.preconditions):
        starts.append(len(links))
        executable = True
        or_entries = index.entries[i] if index.entries else None
        if or_entries is not None or partial:
            families = LinkFamilies(inputs, spread, conflict)
            executable = _entry_links(entries, or_entries, state, i, links=links, rows=families)
        else:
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
            for e, (x, pooled) in enumerate(effects[i]):
                if x in true:
                    continue
                guard = guards[i][e] if guards else None
                successors = pooled if guard is None else _unguarded(pooled, guard, true)
                if not successors[0]:
                    continue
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


def _entry_links(
    entries: tuple[_Precondition, ...],
    or_entries: tuple[frozenset[str], ...] | None,
    state: WorldState,
    i: int,
    *,
    links: list[Link],
    rows: LinkFamilies,
) -> bool:
    """The precondition links of behaviour i when it has OR entries or the state has
    degrees (module docstring, (OR-1)–(OR-3)); returns whether every entry holds."""
    environment_kind = _KIND[LinkType.ENVIRONMENT]
    true, partial = state.keys, state.degrees
    inputs, spread, conflict = rows.inputs, rows.spread, rows.conflict
    groups = or_entries or tuple(frozenset((x,)) for x, *_rest in entries)
    entry_of = {key: group for group in groups for key in group}
    met = {group: not group.isdisjoint(true) for group in groups}
    live = {group: sum(1 for key in group if key in true or key in partial) for group in groups}
    for x, environment, sharing, conflictors, predecessors in entries:
        group = entry_of[x]
        t = max(live[group], 1)
        if x in true or x in partial:
            links.append(environment)
            inputs.add(environment, environment_kind, -1, i, sharing * t)
        if x in true:
            if conflictors is not None:
                links.extend(conflictors[0])
                conflict.extend(_scaled(conflictors, t))
        elif not met[group] and predecessors is not None:
            links.extend(predecessors[0])
            spread.extend(predecessors)
    return all(met.values())


def _scaled(segment: _Segment, t: int) -> _Segment:
    """The segment with every fan-out N multiplied by t (OR-2)."""
    if t == 1:
        return segment
    links, kinds, sources, targets, fans = segment
    return links, kinds, sources, targets, tuple(n * t for n in fans)


def _unguarded(segment: _Segment, guard: _Guards, true: frozenset[str]) -> _Segment:
    """The successor links of the segment whose target's entry for X does not hold."""
    kept = [k for k, entry in enumerate(guard) if entry is None or entry.isdisjoint(true)]
    if len(kept) == len(guard):
        return segment
    links, kinds, sources, targets, fans = segment
    return (
        tuple(links[k] for k in kept),
        tuple(kinds[k] for k in kept),
        tuple(sources[k] for k in kept),
        tuple(targets[k] for k in kept),
        tuple(fans[k] for k in kept),
    )


def explicit_links(spec: Iterable[tuple[LinkType, str, str]]) -> tuple[Link, ...]:
    """Links given directly between named nodes (the abstract networks of §4.2, §4.3)."""
    return annotate_goals([Link(t, s, d) for t, s, d in spec])


def behaviour_link_types() -> tuple[LinkType, ...]:
    """The link types between two behaviours."""
    return _BEHAVIOUR_LINKS
