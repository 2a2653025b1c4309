"""The numpy backend of the Maes-family strategies: links as index arrays (option ``backend``).

`LinkPool` holds every link a set of behaviours can have, as arrays — per family its
source, target, proposition and fan-out N — and is made once per behaviour set (it
depends on the behaviours' lists only, §2.2.4.2). A decision then masks the pool by the
state (`ActiveState`: which propositions are true, which behaviours executable), takes
the coefficients of `coefficients` as arrays (`ArrayPlan`, made once per view) and an
iteration is a few array operations:

    α' = α + e + Σ_spread c·α(source) − Σ_conflict taken,   α(t) = norm_π(α')

with e the external input per behaviour. Link objects are made only when something
reads them (`NetworkView.links`, `Decision.links`). The numbers are those of the python
reference (`spreading.maes`) up to summation order (tests/engine/test_backends.py).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from itertools import chain, count, repeat
from operator import attrgetter, is_, itemgetter
from typing import Any

import numpy as np
import numpy.typing as npt

from app.engine.annotation import strongly_connected_components
from app.engine.coefficients import check_gamma, link_weights
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.options import ConflictLimit, ConflictorFan, MaesOptions, Negative
from app.engine.view import NetworkView, Parameters, SpreadStep
from app.engine.vocabulary import Division, GoalCount, LinkType

Ints = npt.NDArray[np.int64]
Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Pairs:
    """Links of one type between behaviours for one proposition each: x → y for p.

    `fan` is N (the links of this type leaving x for p), `fan_all` the size of p's
    whole group on the receiving side, x included when it is in it itself.
    """

    source: Ints
    target: Ints
    prop: Ints
    fan: Ints
    fan_all: Ints


def _join(
    left_owner: Ints, left_prop: Ints, right_owner: Ints, right_prop: Ints, props: int
) -> tuple[Pairs, Ints]:
    """Every (x, y, p) with (x, p) a left row, (y, p) a right row and x ≠ y, in the order
    of the left rows, then of the right rows (the order `links.build_links` uses); and
    per pair its right row (`_mirror` makes the reverse family from it)."""
    order = np.argsort(right_prop, kind="stable")
    per_prop = np.bincount(right_prop, minlength=props)
    starts = np.cumsum(per_prop) - per_prop
    counts = per_prop[left_prop]
    rows = np.repeat(np.arange(len(left_prop)), counts)
    offsets = np.arange(len(rows)) - np.repeat(np.cumsum(counts) - counts, counts)
    right_rows = order[starts[left_prop][rows] + offsets]
    target = right_owner[right_rows]
    source = left_owner[rows]
    keep = source != target
    rows, source, target, right_rows = rows[keep], source[keep], target[keep], right_rows[keep]
    fan = np.bincount(rows, minlength=len(left_prop))[rows]
    return Pairs(source, target, left_prop[rows], fan, counts[rows]), right_rows


def _mirror(pairs: Pairs, right_rows: Ints, right_count: int, left_per_prop: Ints) -> Pairs:
    """The family y → x for p of a joined family x → y for p: the same pairs reversed,
    N counted per right row (links y → · for p), the whole group from the left side."""
    fan = np.bincount(right_rows, minlength=right_count)[right_rows]
    return Pairs(pairs.target, pairs.source, pairs.prop, fan, left_per_prop[pairs.prop])


@dataclass(frozen=True)
class LinkPool:
    """Every possible link of a set of behaviours, as arrays (module docstring).

    Behaviours are numbered by position, propositions (normalised) by their first row.
    """

    behaviours: tuple[Behaviour, ...]
    names: tuple[str, ...]
    props: Mapping[str, int]
    """Proposition (normalised) → its number (`of`)."""
    proposition_slots: int
    """Length of a truth vector: above every number, with a spare last entry."""
    pre_count: Ints
    add_count: Ints
    delete_count: Ints
    pre_owner: Ints
    pre_prop: Ints
    environment_fan: Ints
    """N of the environment link of each precondition row: behaviours needing p."""
    adders: _Groups
    """Per proposition, the behaviours adding it (receivers of a goal link)."""
    deleters: _Groups
    predecessor: Pairs
    successor: Pairs
    conflictor: Pairs
    conflict_pair: Ints
    """Per conflictor row, its (source, target) pair: Maes' Σ_j over the links x → y."""
    pair_source: Ints
    pair_target: Ints
    pair_reverse: Ints
    """Per pair x → y, the pair y → x, or -1 when there is none."""
    by_name: Mapping[str, Behaviour] = field(default_factory=dict)
    memo: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)
    """Coefficients per (rule, parameters, N reading), made on first use (`_static`)."""

    @classmethod
    def of(cls, behaviours: Sequence[Behaviour]) -> LinkPool:
        behaviours = tuple(behaviours)
        pre_groups = list(map(attrgetter("pre_items"), behaviours))
        add_groups = list(map(attrgetter("add_keys"), behaviours))
        del_groups = list(map(attrgetter("delete_keys"), behaviours))
        pre_keys = [k for items in pre_groups for k, _label in items]
        add_keys = list(chain.from_iterable(add_groups))
        del_keys = list(chain.from_iterable(del_groups))
        # A proposition's number is its first row among every pre, add and delete row
        # (so numbers are sparse, below the number of rows, and in order of first use).
        props: dict[str, int] = {}
        rows = len(pre_keys) + len(add_keys) + len(del_keys)
        numbers = np.fromiter(
            map(props.setdefault, chain(pre_keys, add_keys, del_keys), count()), np.int64, rows
        )
        everyone = np.arange(len(behaviours))

        def owners(groups: list[Any]) -> Ints:
            return np.repeat(everyone, np.fromiter(map(len, groups), np.int64, len(groups)))

        pa, ad = len(pre_keys), len(pre_keys) + len(add_keys)
        po, pp = owners(pre_groups), numbers[:pa]
        ao, ap = owners(add_groups), numbers[pa:ad]
        do, dp = owners(del_groups), numbers[ad:]
        n = rows + 1  # numbers are below it (+1 for `activate`'s spare entry)
        conflictor, _rows = _join(po, pp, do, dp, n)
        predecessor, add_rows = _join(po, pp, ao, ap, n)
        per_pre = np.bincount(pp, minlength=n)
        size = max(len(behaviours), 1)
        keys = conflictor.source * size + conflictor.target
        unique, conflict_pair = np.unique(keys, return_inverse=True)
        reverse_keys = (unique % size) * size + unique // size
        by_reverse = np.argsort(reverse_keys)  # sorted needles search several times faster
        where = np.empty_like(by_reverse)
        where[by_reverse] = np.searchsorted(unique, reverse_keys[by_reverse])
        where = np.minimum(where, max(len(unique) - 1, 0))
        found = unique[where] == reverse_keys if len(unique) else np.zeros(0, np.bool_)
        names = tuple(map(attrgetter("name"), behaviours))
        return cls(
            behaviours=behaviours,
            names=names,
            by_name=dict(zip(names, behaviours, strict=True)),
            props=props,
            proposition_slots=n,
            pre_count=np.bincount(po, minlength=len(behaviours)),
            add_count=np.bincount(ao, minlength=len(behaviours)),
            delete_count=np.bincount(do, minlength=len(behaviours)),
            pre_owner=po,
            pre_prop=pp,
            environment_fan=per_pre[pp],
            adders=_groups(ao, ap, n),
            deleters=_groups(do, dp, n),
            predecessor=predecessor,
            successor=_mirror(predecessor, add_rows, len(ap), per_pre),
            conflictor=conflictor,
            conflict_pair=conflict_pair.reshape(-1),
            pair_source=unique // size,
            pair_target=unique % size,
            pair_reverse=np.where(found, where, -1),
        )

    @cached_property
    def position(self) -> Mapping[str, int]:
        """Behaviour name → position."""
        return {name: i for i, name in enumerate(self.names)}

    @cached_property
    def pre_start(self) -> Ints:
        """Per behaviour, its first precondition row (a behaviour's rows are contiguous)."""
        start: Ints = np.cumsum(self.pre_count) - self.pre_count
        return start

    @cached_property
    def spread_family(self) -> tuple[Ints, Ints, Ints, int]:
        """(source, target, proposition) of the predecessor rows then the successor
        rows, and the number of predecessor rows: the links that spread activation."""
        pred, succ = self.predecessor, self.successor
        return (
            np.concatenate([pred.source, succ.source]),
            np.concatenate([pred.target, succ.target]),
            np.concatenate([pred.prop, succ.prop]),
            len(pred.source),
        )

    @classmethod
    def shared(cls, behaviours: Sequence[Behaviour]) -> LinkPool:
        """The pool of these very behaviour objects, kept for the last few such sets.

        A robot rebuilds its network every tick (§3.4) from the same stored behaviours;
        like `PropositionIndex.shared`, keyed by the behaviours' identities (a pool
        holds its behaviours, so their identities cannot be reused while it is kept).
        """
        key = tuple(map(id, behaviours))
        with _SHARED_LOCK:
            pool = _SHARED.get(key)
            if pool is not None and all(map(is_, pool.behaviours, behaviours)):
                _SHARED.move_to_end(key)
                return pool
        pool = cls.of(behaviours)
        with _SHARED_LOCK:
            _SHARED[key] = pool
            while len(_SHARED) > _SHARED_SIZE:
                _SHARED.popitem(last=False)
        return pool

    def activate(self, state: WorldState) -> ActiveState:
        """The pool under `state`: true propositions and executable behaviours.

        One dictionary look-up per true proposition (keys are interned,
        `model.normalise`); a proposition no behaviour names goes to a spare last entry.
        """
        keys = state.keys
        truth = np.zeros(self.proposition_slots, dtype=np.bool_)
        truth[np.fromiter(map(self.props.get, keys, repeat(-1)), np.int64, len(keys))] = True
        pre_true = truth[self.pre_prop]
        unmet = np.bincount(self.pre_owner[~pre_true], minlength=len(self.names))
        return ActiveState(self, state, truth, unmet == 0, pre_true)


@dataclass(frozen=True)
class _Groups:
    """Per proposition, the owners of its rows in owner order (compressed rows)."""

    start: Ints
    members: Ints

    def __getitem__(self, prop: int) -> Ints:
        return self.members[self.start[prop] : self.start[prop + 1]]


def _groups(owner: Ints, prop: Ints, props: int) -> _Groups:
    order = np.argsort(prop, kind="stable")
    start = np.concatenate([[0], np.cumsum(np.bincount(prop, minlength=props))])
    return _Groups(start.astype(np.int64), owner[order])


_SHARED: OrderedDict[tuple[int, ...], LinkPool] = OrderedDict()
_SHARED_SIZE = 8
_SHARED_LOCK = threading.Lock()


def forget_shared_pools() -> None:
    """Drop the pools `LinkPool.shared` keeps (benchmarks time a cold start)."""
    with _SHARED_LOCK:
        _SHARED.clear()


@dataclass(frozen=True)
class ActiveState:
    """A `LinkPool` under one world state (`NetworkView.arrays`)."""

    pool: LinkPool
    state: WorldState
    truth: Bools
    """Per proposition: true in the state."""
    executable: Bools
    """Per behaviour: every precondition true (§2.2.4.2.3)."""
    pre_true: Bools
    """Per precondition row: its proposition is true (an active environment link)."""

    def executable_names(self) -> frozenset[str]:
        chosen = np.flatnonzero(self.executable).tolist()
        if len(chosen) < 2:
            return frozenset(self.pool.names[i] for i in chosen)
        return frozenset(itemgetter(*chosen)(self.pool.names))


def _factor(mode: Division, weight: float, m: Ints) -> Floats:
    """weight × `coefficients.m_factor(mode, max(M, 1))`, per entry."""
    m = np.maximum(m, 1)
    if mode is Division.ON:
        return weight * (1.0 / m)
    if mode is Division.OFF:
        return np.full(len(m), weight * 1.0)
    return weight * (0.5 * (1.0 + 1.0 / m))


@dataclass
class ArrayPlan:
    """The coefficients of one view's active links, as arrays (`coefficients.Plan`'s twin)."""

    names: tuple[str, ...]
    external: Floats
    """Total input from state, goals and protected goals per behaviour."""
    inputs: list[tuple[LinkType, str, Ints, Floats]]
    """Goal and protected-goal inputs per goal: (type, goal, targets, amounts), for
    contributions."""
    environment: tuple[Bools, Floats]
    """Per precondition row: active, and its environment amount, for contributions."""
    spread: tuple[Ints, Ints, Floats, Bools]
    """(source, target, coefficient, is-successor) of predecessor and successor links."""
    pair_coefficient: Floats
    """Per pair of the pool, Σ of its active links' coefficients (0 when none is active)."""
    pair_active: Bools
    pair_mutual: Bools
    conflict_rows: Ints
    """The active conflictor rows, with `link_coefficient` for the per-link limit."""
    link_coefficient: Floats


@dataclass(frozen=True)
class _Static:
    """Coefficients that depend on the behaviours, rule and parameters only, per pool row
    (None for the predecessor family when M is MAX(M, G), which depends on the state)."""

    environment: Floats
    spread: Floats | None
    """Predecessor rows, then successor rows."""
    successor: Floats
    conflictor: Floats | None


def _static(pool: LinkPool, params: Parameters, options: MaesOptions) -> _Static:
    rule = options.rule
    key = ("static", rule, params.phi, params.gamma, params.delta, options.conflictor_fan)
    cached = pool.memo.get(key)
    if cached is not None:
        result: _Static = cached
        return result
    weights = link_weights(params)
    pred, succ, con = pool.predecessor, pool.successor, pool.conflictor
    env = _factor(rule.environment, weights[LinkType.ENVIRONMENT], pool.pre_count[pool.pre_owner])
    s_coef = _factor(rule.environment, weights[LinkType.SUCCESSOR], pool.pre_count[succ.target])
    p_coef: Floats | None = None
    c_coef: Floats | None = None
    if rule.goal_count is None:
        p_coef = _factor(
            rule.predecessor, weights[LinkType.PREDECESSOR], pool.add_count[pred.target]
        )
        c_coef = _factor(
            rule.predecessor, weights[LinkType.CONFLICTOR], pool.delete_count[con.target]
        )
    if rule.by_n:
        env = env / pool.environment_fan
        s_coef = s_coef / succ.fan
        if p_coef is not None and c_coef is not None:
            p_coef = p_coef / pred.fan
            c_coef = c_coef / _conflictor_fan(pool, options)
    result = _Static(
        environment=env,
        spread=np.concatenate([p_coef, s_coef]) if p_coef is not None else None,
        successor=s_coef,
        conflictor=c_coef,
    )
    pool.memo[key] = result
    return result


def _conflictor_fan(pool: LinkPool, options: MaesOptions) -> Ints:
    con = pool.conflictor
    return con.fan_all if options.conflictor_fan is ConflictorFan.ALL else con.fan


def plan_arrays(view: NetworkView, params: Parameters, options: MaesOptions) -> ArrayPlan:
    """The view's `ArrayPlan` for these options and parameters, made once per view."""
    key = (options, params.phi, params.gamma, params.delta)
    cached = view.memo.get("maes.arrays")
    if cached is not None and cached[0] == key:
        plan: ArrayPlan = cached[1]
        return plan
    plan = _make_plan(view.arrays, view.goals, params, options)
    view.memo["maes.arrays"] = (key, plan)
    return plan


def _make_plan(
    active: ActiveState, goals: Mapping[str, Goal], params: Parameters, options: MaesOptions
) -> ArrayPlan:
    pool, truth = active.pool, active.truth
    static = _static(pool, params, options)
    count = len(pool.names)
    # Environment X → A per true precondition: φ·f(M = #pre(A)) / N · w(A).
    pre_true = active.pre_true
    env = static.environment
    if options.environment_weights:
        by_name = options.weights
        scale = np.array([by_name.get(name, 1.0) for name in pool.names])
        env = env * scale[pool.pre_owner]
    external = np.bincount(pool.pre_owner, weights=env * pre_true, minlength=count).astype(
        np.float64, copy=False
    )  # an empty bincount is of integers
    inputs, seeds = _goal_inputs(pool, active, goals, params, options, external=external)
    # Between behaviours: predecessor for a false precondition, successor from an
    # executable behaviour for a false added proposition, conflictor for a true one.
    sp_source, sp_target, sp_prop, split = pool.spread_family
    spread_on = ~truth[sp_prop]
    spread_on[split:] &= active.executable[sp_source[split:]]
    spread_rows = np.flatnonzero(spread_on)
    con = pool.conflictor
    con_rows = np.flatnonzero(truth[con.prop])
    if params.gamma == 0 and (len(spread_rows) or len(con_rows)):
        check_gamma(params)
    if static.spread is not None and static.conflictor is not None:
        s_coef = static.spread[spread_rows]
        c_coef = static.conflictor[con_rows]
    else:
        s_coef, c_coef = _with_goal_counts(
            pool,
            params,
            options,
            seeds=seeds,
            pred_on=spread_on[:split],
            spread_rows=spread_rows,
            con_rows=con_rows,
            successor=static.successor,
        )
    pair_of = pool.conflict_pair[con_rows]
    pairs = len(pool.pair_source)
    pair_coefficient = np.bincount(pair_of, weights=c_coef, minlength=pairs).astype(
        np.float64, copy=False
    )
    pair_active = np.zeros(pairs, dtype=np.bool_)
    pair_active[pair_of] = True
    reverse = pool.pair_reverse
    mutual = pair_active & (reverse >= 0) & pair_active[reverse]
    return ArrayPlan(
        names=pool.names,
        external=external,
        inputs=inputs,
        environment=(pre_true, env),
        spread=(
            sp_source[spread_rows],
            sp_target[spread_rows],
            s_coef,
            spread_rows >= split,
        ),
        pair_coefficient=pair_coefficient,
        pair_active=pair_active,
        pair_mutual=mutual,
        conflict_rows=con_rows,
        link_coefficient=c_coef,
    )


_GoalInput = tuple[str, str, int, tuple[Ints, Floats], tuple[Ints, Floats]]
"""(goal, key, proposition, (adders, goal amounts), (deleters, protected amounts))."""


def _goal_table(
    pool: LinkPool, goals: Mapping[str, Goal], params: Parameters, options: MaesOptions
) -> list[_GoalInput]:
    """Per goal taking part whose proposition a behaviour names, the receivers and
    amounts of its goal links and of its protected-goal links (unsigned), made once per
    goal set (kept for the last one asked, compared by identity: goals are immutable).

    Goal Y → A: γ·m(Y)·f(M = #add(A)) / N; protected goal: δ·m(Y)·f(#del(A)) / N.
    """
    given = tuple(goals.values())
    key = ("goals", options.rule, params.gamma, params.delta)
    cached = pool.memo.get(key)
    if cached is not None and len(cached[0]) == len(given) and all(map(is_, cached[0], given)):
        table: list[_GoalInput] = cached[1]
        return table
    rule = options.rule
    weights = link_weights(params)
    table = []
    for goal in given:
        if not goal.takes_part:
            continue
        p = pool.props.get(goal.key)
        if p is None:
            continue
        parts = []
        for receivers, m, link_type in (
            (pool.adders[p], pool.add_count, LinkType.GOAL),
            (pool.deleters[p], pool.delete_count, LinkType.PROTECTED_GOAL),
        ):
            amount = _factor(rule.goal, weights[link_type], m[receivers])
            if rule.by_n and len(receivers):
                amount = amount / len(receivers)
            parts.append((receivers, amount * goal.motivation))
        table.append((goal.name, goal.key, p, parts[0], parts[1]))
    pool.memo[key] = (given, table)
    return table


def _goal_inputs(
    pool: LinkPool,
    active: ActiveState,
    goals: Mapping[str, Goal],
    params: Parameters,
    options: MaesOptions,
    *,
    external: Floats,
) -> tuple[list[tuple[LinkType, str, Ints, Floats]], dict[str, Ints]]:
    """Goal and protected-goal input (`_goal_table`): a goal already true in the state
    takes energy away from the behaviours deleting it, any other gives energy to the
    behaviours adding it.

    Adds them to `external`; returns them per goal and the goal links' targets (seeds).
    """
    inputs: list[tuple[LinkType, str, Ints, Floats]] = []
    seeds: dict[str, Ints] = {}
    truth = active.truth
    for name, _key, p, (adders, gain), (deleters, loss) in _goal_table(
        pool, goals, params, options
    ):
        # the receivers of one goal are distinct behaviours: indexed += adds once each
        if truth[p]:
            if len(deleters):
                external[deleters] -= loss
                inputs.append((LinkType.PROTECTED_GOAL, name, deleters, -loss))
        elif len(adders):
            seeds[name] = adders
            external[adders] += gain
            inputs.append((LinkType.GOAL, name, adders, gain))
    return inputs, seeds


def _with_goal_counts(
    pool: LinkPool,
    params: Parameters,
    options: MaesOptions,
    *,
    seeds: Mapping[str, Ints],
    pred_on: Bools,
    spread_rows: Ints,
    con_rows: Ints,
    successor: Floats,
) -> tuple[Floats, Floats]:
    """Coefficients of the active spreading and conflictor links when the predecessor
    family divides by MAX(M, G), eq. (4)/(5): G from the active predecessor links."""
    rule = options.rule
    weights = link_weights(params)
    pred, con = pool.predecessor, pool.conflictor
    assert rule.goal_count is not None
    g = _goal_counts(
        len(pool.names), pred.source[pred_on], pred.target[pred_on], seeds, rule.goal_count
    )
    split = len(pred.source)
    pred_rows = spread_rows[spread_rows < split]
    succ_rows = spread_rows[spread_rows >= split] - split
    p_tgt = pred.target[pred_rows]
    p_coef = _factor(
        rule.predecessor,
        weights[LinkType.PREDECESSOR],
        np.maximum(pool.add_count[p_tgt], g[p_tgt]),
    )
    c_tgt = con.target[con_rows]
    c_coef = _factor(
        rule.predecessor,
        weights[LinkType.CONFLICTOR],
        np.maximum(pool.delete_count[c_tgt], g[c_tgt]),
    )
    if rule.by_n:
        p_coef = p_coef / pred.fan[pred_rows]
        c_coef = c_coef / _conflictor_fan(pool, options)[con_rows]
    return np.concatenate([p_coef, successor[succ_rows]]), c_coef


def _goal_counts(
    count: int, source: Ints, target: Ints, seeds: Mapping[str, Ints], mode: GoalCount
) -> Ints:
    """G per behaviour over the active predecessor links x → y (y helps x).

    full: every goal that reaches y along predecessor links from a goal link's target
    (`annotation.goals_by_behaviour`); acyclic: goals carried only between strongly
    connected components, never around a loop (`annotation.acyclic_goal_counts`).
    """
    goals = [0] * count
    for bit, receivers in enumerate(seeds.values()):
        for j in receivers.tolist():
            goals[j] |= 1 << bit
    edges: dict[int, list[int]] = {}
    for s, t in zip(source.tolist(), target.tolist(), strict=True):
        edges.setdefault(s, []).append(t)
    if mode is GoalCount.FULL:
        reached = list(goals)
        for bit in range(len(seeds)):
            mask = 1 << bit
            frontier = [n for n in range(count) if goals[n] & mask]
            while frontier:
                node = frontier.pop()
                for nxt in edges.get(node, ()):
                    if not reached[nxt] & mask:
                        reached[nxt] |= mask
                        frontier.append(nxt)
        goals = reached
    else:
        nodes = set(edges) | set(target.tolist()) | {n for n in range(count) if goals[n]}
        component = strongly_connected_components(nodes, edges)
        for node in sorted(nodes, key=lambda n: -component[n]):
            for nxt in edges.get(node, ()):
                if component[nxt] != component[node]:
                    goals[nxt] |= goals[node]
    return np.array([g.bit_count() for g in goals], dtype=np.int64)


class _Contributions(Mapping[str, Mapping[tuple[LinkType, str], float]]):
    """target → (link type, source) → amount of one iteration, worked out on request."""

    def __init__(self, plan: ArrayPlan, pool: LinkPool, previous: Floats, taken: Floats) -> None:
        self._plan, self._pool = plan, pool
        self._previous, self._taken = previous, taken

    def __getitem__(self, target: str) -> Mapping[tuple[LinkType, str], float]:
        # a decision asks for one behaviour: a scan of the names, not a dict of them all
        try:
            node = self._pool.names.index(target)
        except ValueError:
            raise KeyError(target) from None
        plan, pool, names = self._plan, self._pool, self._plan.names
        out: dict[tuple[LinkType, str], float] = {}

        def add(key: tuple[LinkType, str], amount: float) -> None:
            out[key] = out.get(key, 0.0) + amount

        active, amounts = plan.environment
        start = int(pool.pre_start[node])
        items = pool.behaviours[node].pre_items
        for i, (_key, label) in enumerate(items):
            if active[start + i]:
                add((LinkType.ENVIRONMENT, label), float(amounts[start + i]))
        for link_type, goal, receivers, gains in plan.inputs:
            for amount in gains[receivers == node].tolist():
                add((link_type, goal), amount)
        source, tgt, coefficient, successor = plan.spread
        mine = tgt == node
        for s, c, is_successor in zip(
            source[mine].tolist(),
            coefficient[mine].tolist(),
            successor[mine].tolist(),
            strict=True,
        ):
            link_type = LinkType.SUCCESSOR if is_successor else LinkType.PREDECESSOR
            add((link_type, names[s]), c * float(self._previous[s]))
        mine = plan.pair_active & (pool.pair_target == node)
        for s, amount in zip(
            pool.pair_source[mine].tolist(), self._taken[mine].tolist(), strict=True
        ):
            add((LinkType.CONFLICTOR, names[s]), -amount)
        if not out:
            raise KeyError(target)
        return out

    def _receivers(self) -> list[int]:
        plan, pool = self._plan, self._pool
        nodes = {j for _t, _g, receivers, _a in plan.inputs for j in receivers.tolist()}
        nodes.update(pool.pre_owner[plan.environment[0]].tolist())
        nodes.update(plan.spread[1].tolist())
        nodes.update(pool.pair_target[plan.pair_active].tolist())
        return sorted(nodes)

    def __iter__(self) -> Iterator[str]:
        names = self._plan.names
        return (names[i] for i in self._receivers())

    def __len__(self) -> int:
        return len(self._receivers())


class ArrayActivation(Mapping[str, float]):
    """Activation of a pool's behaviours as one array, read like a dict of names.

    What `spread_arrays` returns, so the next iteration and the selection read the
    array itself instead of converting every behaviour's entry (`array`).
    """

    __slots__ = ("array", "pool")

    def __init__(self, pool: LinkPool, array: Floats) -> None:
        self.pool = pool
        self.array = array

    def __getitem__(self, name: str) -> float:
        return float(self.array[self.pool.position[name]])

    def __contains__(self, name: object) -> bool:
        return name in self.pool.position

    def __iter__(self) -> Iterator[str]:
        return iter(self.pool.names)

    def __len__(self) -> int:
        return len(self.pool.names)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, ArrayActivation) and other.pool is self.pool:
            return bool(np.array_equal(self.array, other.array))
        if not isinstance(other, Mapping):
            return NotImplemented
        return self.as_dict() == dict(other.items())

    __hash__ = None  # type: ignore[assignment]

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.pool.names, self.array.tolist(), strict=True))

    def with_value(self, name: str, value: float) -> ArrayActivation:
        """A copy with one behaviour's activation replaced."""
        array = self.array.copy()
        array[self.pool.position[name]] = value
        return ArrayActivation(self.pool, array)

    def filled(self, value: float) -> ArrayActivation:
        return ArrayActivation(self.pool, np.full(len(self.array), value))


def activation_array(pool: LinkPool, activation: Mapping[str, float]) -> Floats:
    """The activation of the pool's behaviours, in order (0 for any not given)."""
    if isinstance(activation, ArrayActivation) and activation.pool is pool:
        return activation.array
    if not activation:
        return np.zeros(len(pool.names))
    get = activation.get
    names = pool.names
    return np.fromiter((get(name, 0.0) for name in names), dtype=np.float64, count=len(names))


def candidates(
    active: ActiveState,
    activation: Mapping[str, float],
    threshold: float,
    *,
    committed: Sequence[str],
    bonus: float,
    tolerance: float,
) -> list[tuple[str, float]]:
    """(name, energy + any bonus) of the executable behaviours at or above the threshold,
    in declaration order: what `selection.select` scans, found by array arithmetic."""
    pool = active.pool
    energy = activation_array(pool, activation)
    if bonus and committed:
        energy = energy.copy()
        energy[[pool.position[name] for name in committed]] += bonus
    chosen = np.flatnonzero(active.executable & (energy + tolerance >= threshold))
    names = pool.names
    return [(names[i], e) for i, e in zip(chosen.tolist(), energy[chosen].tolist(), strict=True)]


def largest_executable(active: ActiveState, activation: Mapping[str, float]) -> float:
    """max over executable x of |a(x)| (0 when none is executable)."""
    energy = activation_array(active.pool, activation)[active.executable]
    return float(np.abs(energy).max()) if len(energy) else 0.0


def spread_arrays(
    view: NetworkView,
    activation: Mapping[str, float],
    params: Parameters,
    options: MaesOptions,
) -> SpreadStep:
    """One iteration of `spreading.maes.spread_with_rule` on arrays (module docstring)."""
    active: ActiveState = view.arrays
    plan = plan_arrays(view, params, options)
    names = plan.names
    previous = activation_array(active.pool, activation)
    new = previous + plan.external
    source, target, coefficient, _successor = plan.spread
    if len(source):
        new += np.bincount(target, weights=coefficient * previous[source], minlength=len(names))
    taken = _taken(active.pool, plan, previous, options)
    if len(taken):
        new -= np.bincount(active.pool.pair_target, weights=taken, minlength=len(names))
    if options.negative is Negative.CLAMP:
        new = np.maximum(new, 0.0)
    if options.normalise and len(new):
        total = float(new.sum())
        if total > 0:
            new = new * (params.pi * len(new) / total)
    return SpreadStep(
        activation=ArrayActivation(active.pool, new),
        contributions=_Contributions(plan, active.pool, previous, taken),
    )


def _taken(pool: LinkPool, plan: ArrayPlan, previous: Floats, options: MaesOptions) -> Floats:
    """Per conflictor pair, what its source takes from its target (`maes.conflict_amount`).

    Pairs without an active link have coefficient 0 and take nothing.
    """
    a_source = previous[pool.pair_source]
    if not options.maes_conflicts:
        result: Floats = plan.pair_coefficient * a_source
        return result
    a_target = previous[pool.pair_target]
    silenced = plan.pair_mutual & (a_source <= a_target)
    if options.conflict_limit is ConflictLimit.LINK:
        con, rows = pool.conflictor, plan.conflict_rows
        per_link = np.maximum(
            0.0,
            np.minimum(
                plan.link_coefficient * previous[con.source[rows]], previous[con.target[rows]]
            ),
        )
        amount = np.bincount(
            pool.conflict_pair[rows], weights=per_link, minlength=len(a_source)
        ).astype(np.float64)
    else:
        amount = np.maximum(0.0, np.minimum(plan.pair_coefficient * a_source, a_target))
    amount[silenced] = 0.0
    return amount
