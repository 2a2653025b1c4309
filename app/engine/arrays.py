"""The numpy backend of the Maes-family strategies: links as index arrays (option ``backend``).

`LinkPool` holds every link a set of behaviours can have, as arrays — per family its
source, target, proposition and fan-out N — and is made once per behaviour set (it
depends on the behaviours' lists only, §2.2.4.2). What depends on the behaviours and the
rule or the goals only is made once too and kept with the pool (`_static`: every
possible link's coefficient; `_goal_rows`: every possible goal and protected-goal input).
A decision then masks the pool by the state (`ActiveState`: which propositions are
true, which behaviours executable), masks those coefficients by the links the state
makes active (`ArrayPlan`, made once per view: a handful of gathers, no Python loop over
rows), and an iteration is a few array operations:

    α' = α + e + Σ_spread c·α(source) − Σ_conflict taken,   α(t) = norm_π(α')

with e the external input per behaviour. OR preconditions (`links`, (OR-1)–(OR-3)): each
precondition row belongs to an entry (`LinkPool.pre_entry`); an entry is met when one of
its rows is true, predecessor and successor rows are active while their entry is not met,
and environment and conflictor rows are divided by t(e), the entry's rows giving input.
Graded observations multiply an environment row by its proposition's degree. Without
either (the usual case) a plan is `_plain_plan`: every mask is a slice of one gather of
the truth vector (`LinkPool.probe`), or, when the rule's coefficients are fixed by the
behaviour set, one compiled loop (`kernels`, numba); there an iteration is one
`kernels.step` with the plan kept inside it (the plan's arrays are made when the
contributions are read), `kernels.iterate` is any other plan's iteration, and
`kernels.best` / `kernels.above` the selection's scan. G of MAX(M, G) (eq. (4)/(5), `goal_division`)
comes from scipy's graph routines (`_goal_counts`). Link
objects are made only when something reads them (`NetworkView.links`,
`Decision.links`). The numbers are those of the python reference (`spreading.maes`) up
to summation order (tests/engine/test_backends.py).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from itertools import chain, compress, count, repeat
from operator import attrgetter, is_, itemgetter
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from app.engine import kernels
from app.engine.coefficients import check_gamma, link_weights
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.options import ConflictLimit, ConflictorFan, MaesOptions, Negative
from app.engine.selection import choose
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
    left_row: Ints
    """The left row each link was made from (a precondition row for predecessor and
    conflictor links)."""
    right_row: Ints
    """The right row (a precondition row for successor links)."""


def _join(left_owner: Ints, left_prop: Ints, right: _Groups) -> Pairs:
    """Every (x, y, p) with (x, p) a left row, (y, p) a row of `right` and x ≠ y, in the
    order of the left rows, then of the right rows (the order `links.build_links` uses)."""
    per_prop = np.diff(right.start)
    counts = per_prop[left_prop]
    rows = np.repeat(np.arange(len(left_prop)), counts)
    offsets = np.arange(len(rows)) - np.repeat(np.cumsum(counts) - counts, counts)
    at = right.start[left_prop][rows] + offsets
    right_rows, target = right.order[at], right.members[at]
    source = left_owner[rows]
    keep = source != target
    rows, source, target = rows[keep], source[keep], target[keep]
    fan = np.bincount(rows, minlength=len(left_prop))[rows]
    return Pairs(source, target, left_prop[rows], fan, counts[rows], rows, right_rows[keep])


def _mirror(pairs: Pairs, right_count: int, left_per_prop: Ints) -> Pairs:
    """The family y → x for p of a joined family x → y for p: the same pairs reversed
    (the successor links are the predecessor links turned round), N counted per right
    row (the links y → · for p), the receiving group the left side's."""
    fan = np.bincount(pairs.right_row, minlength=right_count)[pairs.right_row]
    return Pairs(
        pairs.target,
        pairs.source,
        pairs.prop,
        fan,
        left_per_prop[pairs.prop],
        pairs.right_row,
        pairs.left_row,
    )


def _rows(lists: Sequence[tuple[tuple[str, str], ...]]) -> tuple[list[str], Ints]:
    """The keys of one list of every behaviour ((key, label) items), flattened in
    order, and per behaviour its number of them."""
    keys = list(map(itemgetter(0), chain.from_iterable(lists)))
    return keys, np.fromiter(map(len, lists), np.int64, len(lists))


_READ = attrgetter("name", "alternatives", "pre_items", "add_items", "delete_items")
"""What a pool reads of each behaviour, in one pass over them."""


@dataclass(frozen=True)
class LinkPool:
    """Every possible link of a set of behaviours, as arrays (module docstring).

    Behaviours are numbered by position, propositions (normalised) by their first row
    among the precondition, add and delete rows (so numbers are sparse, in order of
    first use, and every one below `proposition_slots`).
    """

    behaviours: tuple[Behaviour, ...]
    names: tuple[str, ...]
    props: Mapping[str, int]
    """Proposition (normalised) → its number."""
    proposition_slots: int
    """Length of a truth vector: above every number, the last entry a spare one for
    the propositions of a state that no behaviour names."""
    pre_count: Ints
    """M of the environment and successor links: per behaviour, its precondition
    entries."""
    add_count: Ints
    delete_count: Ints
    pre_owner: Ints
    pre_prop: Ints
    pre_rows: Ints
    """Per behaviour, its precondition rows (alternatives counted one by one)."""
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
    pre_entry: Ints
    """Per precondition row, its entry (numbered over all behaviours; without OR
    entries every row is an entry of its own)."""
    entry_owner: Ints
    """Per entry, its behaviour."""
    alternatives: bool
    """Whether some behaviour has an OR entry."""
    position: Mapping[str, int]
    """Behaviour name → position."""
    by_name: Mapping[str, Behaviour]
    memo: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)
    """What is made once per pool and rule or goals (`_static`, `_goal_rows`)."""

    @classmethod
    def of(cls, behaviours: Sequence[Behaviour]) -> LinkPool:
        behaviours = tuple(behaviours)
        size = len(behaviours)
        read = tuple(zip(*map(_READ, behaviours), strict=True)) or ((),) * 5
        names, alternative, pre_lists, add_lists, delete_lists = read
        pre_keys, pre_rows = _rows(pre_lists)
        add_keys, add_count = _rows(add_lists)
        del_keys, delete_count = _rows(delete_lists)
        props: dict[str, int] = {}
        rows = len(pre_keys) + len(add_keys) + len(del_keys)
        numbers = np.fromiter(
            map(props.setdefault, chain(pre_keys, add_keys, del_keys), count()), np.int64, rows
        )
        n = rows + 1
        pa, ad = len(pre_keys), len(pre_keys) + len(add_keys)
        everyone = np.arange(size)
        po, pp = np.repeat(everyone, pre_rows), numbers[:pa]
        ao, ap = np.repeat(everyone, add_count), numbers[pa:ad]
        do, dp = np.repeat(everyone, delete_count), numbers[ad:]
        alternatives = any(alternative)
        if alternatives:
            entry_counts = np.fromiter(
                map(len, map(attrgetter("pre_entries"), behaviours)), np.int64, size
            )
            local = np.fromiter(
                chain.from_iterable(map(attrgetter("pre_entry"), behaviours)), np.int64, pa
            )
            pre_entry = local + np.repeat(np.cumsum(entry_counts) - entry_counts, pre_rows)
            entry_owner = np.repeat(everyone, entry_counts)
        else:  # every precondition its own entry (`model._entries`)
            entry_counts, pre_entry, entry_owner = pre_rows, np.arange(pa), po
        per_pre = np.bincount(pp, minlength=n)
        adders, deleters = _groups(ao, ap, n), _groups(do, dp, n)
        conflictor = _join(po, pp, deleters)
        predecessor = _join(po, pp, adders)
        successor = _mirror(predecessor, len(ap), per_pre)
        if alternatives:  # (OR-1): N = k(e) · #A(X)
            entry_size = np.bincount(pre_entry, minlength=len(entry_owner))
            k = entry_size[pre_entry[predecessor.left_row]]
            predecessor = Pairs(
                predecessor.source,
                predecessor.target,
                predecessor.prop,
                predecessor.fan * k,
                predecessor.fan_all * k,
                predecessor.left_row,
                predecessor.right_row,
            )
        span = max(size, 1)
        keys = conflictor.source * span + conflictor.target
        # the distinct pairs (source, target), sorted, and each row's pair: np.unique's
        # result, by two radix passes (target, then source) instead of a comparison sort
        order = _stable_order(conflictor.target, span)
        order = order[_stable_order(conflictor.source[order], span)]
        ranked = keys[order]
        first = np.ones(len(ranked), np.bool_)
        first[1:] = ranked[1:] != ranked[:-1]
        unique = ranked[first]
        conflict_pair = np.empty(len(ranked), np.int64)
        conflict_pair[order] = np.cumsum(first) - 1
        reverse_keys = (unique % span) * span + unique // span
        by_reverse = _stable_order(unique % span, span)  # sorted needles search faster
        where = np.empty_like(by_reverse)
        where[by_reverse] = np.searchsorted(unique, reverse_keys[by_reverse])
        where = np.minimum(where, max(len(unique) - 1, 0))
        found = unique[where] == reverse_keys if len(unique) else np.zeros(0, np.bool_)
        return cls(
            behaviours=behaviours,
            names=names,
            position=dict(zip(names, range(size), strict=True)),
            by_name=dict(zip(names, behaviours, strict=True)),
            props=props,
            proposition_slots=n,
            pre_count=entry_counts,
            add_count=add_count,
            delete_count=delete_count,
            pre_owner=po,
            pre_prop=pp,
            pre_rows=pre_rows,
            environment_fan=per_pre[pp],
            adders=adders,
            deleters=deleters,
            predecessor=predecessor,
            successor=successor,
            conflictor=conflictor,
            conflict_pair=conflict_pair,
            pair_source=unique // span,
            pair_target=unique % span,
            pair_reverse=np.where(found, where, -1),
            pre_entry=pre_entry,
            entry_owner=entry_owner,
            alternatives=alternatives,
        )

    @cached_property
    def pre_start(self) -> Ints:
        """Per behaviour, its first precondition row (a behaviour's rows are contiguous)."""
        start: Ints = np.cumsum(self.pre_rows) - self.pre_rows
        return start

    @cached_property
    def zero_activation(self) -> Floats:
        """Activation 0 for every behaviour: what a decision from zero reads (shared, so
        never written: every step makes a new array)."""
        return np.zeros(len(self.names))

    @cached_property
    def zero_energies(self) -> dict[str, float]:
        """Every behaviour's name with activation 0, in order (`ArrayActivation.as_dict`)."""
        return dict.fromkeys(self.names, 0.0)

    @cached_property
    def spread_family(self) -> _SpreadFamily:
        """The predecessor rows then the successor rows, the links that spread energy."""
        pred, succ = self.predecessor, self.successor
        return _SpreadFamily(
            source=np.concatenate([pred.source, succ.source]),
            target=np.concatenate([pred.target, succ.target]),
            split=len(pred.source),
            entry=self.pre_entry[pred.left_row],
        )

    @cached_property
    def incoming(self) -> _Incoming:
        """The spreading rows and the conflictor pairs grouped by receiver (what one
        behaviour's contributions read)."""
        family = self.spread_family
        count = len(self.names)
        return _Incoming(*_by_owner(family.target, count), *_by_owner(self.pair_target, count))

    @cached_property
    def conflict_entry(self) -> Ints:
        """Per conflictor row, the entry of its source's precondition (OR-2)."""
        entry: Ints = self.pre_entry[self.conflictor.left_row]
        return entry

    @cached_property
    def pair_reverse_or_none(self) -> Ints:
        """`pair_reverse` with -1 (none) turned into the number of pairs (an index one
        past the last pair, where a mask of pairs keeps a False)."""
        reverse: Ints = np.where(self.pair_reverse >= 0, self.pair_reverse, len(self.pair_reverse))
        return reverse.astype(np.intp)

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

    @cached_property
    def probe(self) -> Ints:
        """The proposition of every precondition row, then of every conflictor row, then
        of every predecessor row: one gather of the truth vector gives all three masks."""
        probe: Ints = np.concatenate(
            [self.pre_prop, self.conflictor.prop, self.predecessor.prop]
        ).astype(np.intp)
        return probe

    def activate(self, state: WorldState) -> ActiveState:
        """The pool under `state`: true propositions and executable behaviours.

        One dictionary look-up per true proposition (keys are interned,
        `model.normalise`; read in the state's insertion order); a proposition no
        behaviour names goes to the spare last slot. Without OR entries or graded
        observations, one compiled loop when `kernels.available()`.
        """
        size = len(state.keys)
        true_index = np.fromiter(map(self.props.get, state, repeat(-1)), np.intp, size)
        if not self.alternatives and not state.degrees and kernels.available():
            truth, executable = kernels.activate(
                true_index, self.proposition_slots, self.pre_owner, self.pre_prop, self.pre_rows
            )
            return ActiveState(self, state, truth, executable)
        truth = np.zeros(self.proposition_slots, dtype=np.bool_)
        truth[true_index] = True
        probed = truth.take(self.probe)
        pre_true = probed[: len(self.pre_prop)]
        degree: Floats | None = None
        if state.degrees:
            degree = truth.astype(np.float64)
            for key, d in state.degrees.items():
                p = self.props.get(key)
                if p is not None:
                    degree[p] = d
        met: Bools | None = None
        count = len(self.names)
        if self.alternatives:
            met = np.bincount(self.pre_entry[pre_true], minlength=len(self.entry_owner)) > 0
            unmet = np.bincount(self.entry_owner[~met], minlength=count)
            executable = unmet == 0
        else:  # every row true: the true rows of a behaviour are all its rows
            true_rows = np.bincount(self.pre_owner, weights=pre_true, minlength=count)
            executable = true_rows == self.pre_rows
        return ActiveState(self, state, truth, executable, met, degree, probed)


@dataclass(frozen=True)
class _SpreadFamily:
    """The predecessor rows of a pool, then its successor rows (`LinkPool.spread_family`):
    row split + i is row i turned round (`_mirror`)."""

    source: Ints
    target: Ints
    split: int
    """Rows below it are predecessor links, the others successor links."""
    entry: Ints
    """Per predecessor row, the entry of its source's precondition (the entry of the
    successor row split + i is that of row i)."""


@dataclass(frozen=True)
class _Incoming:
    """Rows by receiver: receiver i's spreading rows are ``spread[spread_start[i] :
    spread_start[i + 1]]`` (in row order), likewise its conflictor pairs."""

    spread: Ints
    spread_start: list[int]
    pairs: Ints
    pair_start: list[int]


def _by_owner(owner: Ints, count: int) -> tuple[Ints, list[int]]:
    """The rows sorted by owner (stable) and where each owner's rows start."""
    start = np.zeros(count + 1, np.int64)
    np.cumsum(np.bincount(owner, minlength=count), out=start[1:])
    return _stable_order(owner, count), start.tolist()


@dataclass(frozen=True)
class _Groups:
    """Per proposition, the owners of its rows in owner order (compressed rows)."""

    start: Ints
    members: Ints
    order: Ints
    """The rows, sorted by proposition (stable): `members` is their owners."""

    def __getitem__(self, prop: int) -> Ints:
        return self.members[self.start[prop] : self.start[prop + 1]]


def _stable_order(values: Ints, bound: int) -> Ints:
    """`np.argsort(values, kind="stable")` for 0 ≤ values < bound: on 16-bit keys when
    they fit, which numpy sorts by radix (an order of magnitude faster)."""
    if bound <= 1 << 16:
        order: Ints = np.argsort(values.astype(np.uint16), kind="stable")
    else:
        order = np.argsort(values, kind="stable")
    return order


def _groups(owner: Ints, prop: Ints, props: int) -> _Groups:
    order = _stable_order(prop, props)
    start = np.zeros(props + 1, np.int64)
    np.cumsum(np.bincount(prop, minlength=props), out=start[1:])
    return _Groups(start, owner[order], order)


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
    """Per behaviour: every precondition entry holds (§2.2.4.2.3)."""
    entry_met: Bools | None = None
    """Per entry: one of its rows true (None when no behaviour has an OR entry: then a
    row's entry is met exactly when its proposition is true)."""
    degree: Floats | None = None
    """Per proposition: 1 true, d partly true, 0 false (None without graded observations)."""
    gathered: Bools | None = None
    """`probed`, when `LinkPool.activate` made it (the compiled loop does not)."""

    @cached_property
    def probed(self) -> Bools:
        """`truth` at `LinkPool.probe`: the precondition, conflictor and predecessor rows."""
        if self.gathered is not None:
            return self.gathered
        probed: Bools = self.truth.take(self.pool.probe)
        return probed

    @property
    def pre_true(self) -> Bools:
        """Per precondition row: its proposition is true."""
        return self.probed[: len(self.pool.pre_prop)]

    def executable_names(self) -> frozenset[str]:
        """The names the executable mask picks, by its bytes (0 or 1 each): a third of
        the time of `flatnonzero` and a gather of names, measured after a python-row
        decision had evicted the caches (README, "fourth pass")."""
        return frozenset(compress(self.pool.names, self.executable.tobytes()))


def _factor(mode: Division, weight: float, m: Ints) -> Floats:
    """weight × `coefficients.m_factor(mode, max(M, 1))`, per entry."""
    m = np.maximum(m, 1)
    if mode is Division.ON:
        return weight * (1.0 / m)
    if mode is Division.OFF:
        return np.full(len(m), weight * 1.0)
    return weight * (0.5 * (1.0 + 1.0 / m))


def _sums(index: Ints, weights: Floats | Bools, size: int) -> Floats:
    """Σ of the weights per index, for indices below `size` (`np.bincount`, float)."""
    total: Floats = np.bincount(index, weights=weights, minlength=size)  # type: ignore[assignment]
    return total


@dataclass
class ArrayPlan:
    """The coefficients of one view's active links, as arrays (`coefficients.Plan`'s twin).

    Every family keeps the pool's rows: a link the state does not make has its row
    masked off (`*_on`) and weighs nothing, so a plan is a few gathers and no compaction.
    """

    names: tuple[str, ...]
    external: Floats
    """Total input from state, goals and protected goals per behaviour."""
    environment: Floats
    """Per precondition row, its environment input (0 when it gives none)."""
    environment_on: Bools
    """Per precondition row: an environment link X → A (X true or partly true)."""
    goals: _GoalRows
    goal_on: Bools
    """Per goal row: that goal or protected-goal link is made in this state."""
    spread_on: Bools
    """Per row of `LinkPool.spread_family`: the link is active."""
    spread_coefficient: Floats
    """Per row of `LinkPool.spread_family`: its coefficient (read where active)."""
    spread_weight: Floats
    """The coefficient where the link is active, else 0 (what an iteration multiplies)."""
    conflict_on: Bools
    """Per conflictor row: active (its proposition true)."""
    link_coefficient: Floats
    """Per conflictor row: its coefficient (read where active), for the per-link limit."""
    pair_coefficient: Floats
    """Per pair of the pool, Σ of its active links' coefficients (0 when none is active)."""
    pair_active: Bools
    pair_mutual: Bools


@dataclass(frozen=True)
class _Static:
    """Coefficients that depend on the behaviours, rule, parameters and environment
    weights only, per pool row (None for the predecessor family when M is MAX(M, G),
    which depends on the state)."""

    environment: Floats
    """φ·f(M = #pre(A)) / N per precondition row (/ N when the rule divides by N)."""
    environment_weight: Floats | None
    """Per precondition row, its behaviour's `environment_weights` factor (None: all 1)."""
    weighted_environment: Floats
    """`environment` times `environment_weight` (what `kernels.plan` reads; (e·w)·on
    equals the array path's (e·on)·w for on in {0, 1})."""
    spread: Floats | None
    """Predecessor rows, then successor rows."""
    successor: Floats
    conflictor: Floats | None


def _static(pool: LinkPool, params: Parameters, options: MaesOptions) -> _Static:
    last = pool.memo.get("static.last")
    if last is not None and last[0] is params and last[1] is options:
        # the same frozen objects as the last decision: no key to hash (an engine
        # passes the same parameters and options every decision)
        same: _Static = last[2]
        return same
    result = _static_for(pool, params, options)
    pool.memo["static.last"] = (params, options, result)
    return result


def _static_for(pool: LinkPool, params: Parameters, options: MaesOptions) -> _Static:
    rule = options.rule
    key = (
        "static",
        rule,
        params.phi,
        params.gamma,
        params.delta,
        options.conflictor_fan,
        options.environment_weights,
    )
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
    scale: Floats | None = None
    if options.environment_weights:
        by_name = options.weights
        scale = np.array([by_name.get(name, 1.0) for name in pool.names])[pool.pre_owner]
    result = _Static(
        environment=env,
        environment_weight=scale,
        weighted_environment=env if scale is None else env * scale,
        spread=np.concatenate([p_coef, s_coef]) if p_coef is not None else None,
        successor=s_coef,
        conflictor=c_coef,
    )
    pool.memo[key] = result
    return result


def _conflictor_fan(pool: LinkPool, options: MaesOptions) -> Ints:
    con = pool.conflictor
    return con.fan_all if options.conflictor_fan is ConflictorFan.ALL else con.fan


@dataclass(frozen=True)
class _GoalRows:
    """Every goal and protected-goal input the goals can give, one row per (goal,
    receiver), goals in order, each goal's goal links then its protected-goal links.

    Goal Y → A: γ·m(Y)·f(M = #add(A)) / N, made while Y is false; protected goal
    Y → A: −δ·m(Y)·f(M = #del(A)) / N, made while Y is true (N: the receivers).
    """

    goal: Ints
    """Per row, the goal's position in `names`."""
    names: tuple[str, ...]
    receiver: Ints
    amount: Floats
    """Signed: what the row adds to its receiver's input when it is made."""
    prop: Ints
    """Per row, the goal's proposition."""
    protected: Bools
    """Per row: a protected-goal link (made while the proposition is true)."""
    targets: Ints
    """`LinkPool.pre_owner` then `receiver`: one `bincount` sums every external input."""
    seeds: tuple[tuple[str, int, Ints], ...]
    """(goal, proposition, its adders) of every goal with adders (`_goal_counts`)."""

    def on(self, truth: Bools) -> Bools:
        """Per row: the link is made (goal false, or protected goal true)."""
        made: Bools = truth[self.prop] == self.protected
        return made


def _goal_rows(
    pool: LinkPool, goals: Mapping[str, Goal], params: Parameters, options: MaesOptions
) -> _GoalRows:
    """The pool's `_GoalRows` for these goals, kept while the goals are equal."""
    given = tuple(goals.values())
    last = pool.memo.get("goals.last")
    if last is not None and last[0] is params and last[1] is options and last[2] == given:
        same: _GoalRows = last[3]  # as in `_static`: no key to hash
        return same
    rows = _goal_rows_for(pool, given, goals, params, options)
    pool.memo["goals.last"] = (params, options, given, rows)
    return rows


def _goal_rows_for(
    pool: LinkPool,
    given: tuple[Goal, ...],
    goals: Mapping[str, Goal],
    params: Parameters,
    options: MaesOptions,
) -> _GoalRows:
    key = ("goals", options.rule.goal, options.rule.by_n, params.gamma, params.delta)
    cached = pool.memo.get(key)
    if cached is not None and cached[0] == given:
        rows: _GoalRows = cached[1]
        return rows
    rule = options.rule
    weights = link_weights(params)
    parts: list[tuple[int, Ints, Floats, int, bool]] = []
    seeds: list[tuple[str, int, Ints]] = []
    names = tuple(goals)
    for position, goal in enumerate(given):
        if not goal.takes_part:
            continue
        p = pool.props.get(goal.key)
        if p is None:
            continue
        for receivers, m, link_type, sign in (
            (pool.adders[p], pool.add_count, LinkType.GOAL, 1.0),
            (pool.deleters[p], pool.delete_count, LinkType.PROTECTED_GOAL, -1.0),
        ):
            if not len(receivers):
                continue
            amount = _factor(rule.goal, weights[link_type], m[receivers])
            if rule.by_n:
                amount = amount / len(receivers)
            amount = amount * goal.motivation
            parts.append((position, receivers, amount * sign, p, sign < 0))
            if sign > 0:
                seeds.append((goal.name, p, receivers))
    receiver = np.concatenate([r for _g, r, _a, _p, _s in parts] or [np.zeros(0, np.int64)])
    lengths = [len(r) for _g, r, _a, _p, _s in parts]
    rows = _GoalRows(
        goal=np.repeat(np.array([g for g, *_ in parts], np.int64), lengths),
        names=names,
        receiver=receiver.astype(np.int64),
        amount=np.concatenate([a for _g, _r, a, _p, _s in parts] or [np.zeros(0)]),
        prop=np.repeat(np.array([p for _g, _r, _a, p, _s in parts], np.int64), lengths),
        protected=np.repeat(np.array([s for *_, s in parts], np.bool_), lengths),
        targets=np.concatenate([pool.pre_owner, receiver]).astype(np.int64),
        seeds=tuple(seeds),
    )
    pool.memo[key] = (given, rows)
    return rows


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
    if active.entry_met is None and active.degree is None:
        return _plain_plan(active, goals, params, options)
    pool, truth = active.pool, active.truth
    static = _static(pool, params, options)
    by_n = options.rule.by_n
    # Environment X → A per true precondition: φ·f(M = #pre(A)) / N · w(A), times the
    # degree d(X) and divided by t(e) (OR-2) for OR entries and graded observations.
    degree = active.degree
    env = static.environment
    live: Floats | None = None
    if degree is None:
        env_on = active.pre_true
    else:
        env_degree = degree[pool.pre_prop]
        env_on = env_degree > 0
    if pool.alternatives or degree is not None:
        live = np.maximum(_sums(pool.pre_entry, env_on, len(pool.entry_owner)), 1.0)
        if degree is not None:
            env = env * env_degree
        if by_n:
            env = env / live[pool.pre_entry]
    if static.environment_weight is not None:
        env = env * static.environment_weight
    if degree is None:
        env = env * env_on
    goal_rows = _goal_rows(pool, goals, params, options)
    goal_on = goal_rows.on(truth)
    external = _sums(
        goal_rows.targets, np.concatenate([env, goal_rows.amount * goal_on]), len(pool.names)
    )
    # Between behaviours: predecessor for a false precondition, successor from an
    # executable behaviour for a false added proposition, conflictor for a true one.
    family, con = pool.spread_family, pool.conflictor
    split = family.split
    met = active.entry_met
    spread_on = np.empty(2 * split, np.bool_)
    pred_on = spread_on[:split]
    if met is None:
        np.logical_not(truth[pool.predecessor.prop], out=pred_on)
    else:  # an alternative's maker helps only while its entry is not met (OR-1, OR-3)
        np.logical_not(met[family.entry], out=pred_on)
    # the successor rows are the predecessor rows reversed (`_mirror`): the same x, y, p
    # (an unmet entry has no true row), from y when y is executable
    np.logical_and(pred_on, active.executable[pool.predecessor.target], out=spread_on[split:])
    conflict_on = truth[con.prop]
    s_coef, c_coef = _link_coefficients(
        pool,
        params,
        options,
        static=static,
        goal_rows=goal_rows,
        truth=truth,
        spread_on=spread_on,
        conflict_on=conflict_on,
    )
    if live is not None and by_n:  # (OR-2): N = t(e)·N(X) (+1 for x, "all")
        base = _conflictor_fan(pool, options)
        fan = con.fan
        t = live[pool.conflict_entry]
        c_coef = c_coef * (base / (fan * t + (base - fan)))
    return _finish_plan(
        pool,
        external=external,
        env=env,
        env_on=env_on,
        goal_rows=goal_rows,
        goal_on=goal_on,
        spread_on=spread_on,
        s_coef=s_coef,
        conflict_on=conflict_on,
        c_coef=c_coef,
    )


def _link_coefficients(
    pool: LinkPool,
    params: Parameters,
    options: MaesOptions,
    *,
    static: _Static,
    goal_rows: _GoalRows,
    truth: Bools,
    spread_on: Bools,
    conflict_on: Bools,
) -> tuple[Floats, Floats]:
    """The spreading and conflictor coefficients of this state's rows: the behaviour set's
    own (`_static`) or, under `goal_division`, those with this state's G (`_with_goal_counts`);
    γ = 0 is refused once a link is active (`check_gamma`)."""
    if params.gamma == 0 and (spread_on.any() or conflict_on.any()):
        check_gamma(params)
    if static.spread is not None and static.conflictor is not None:
        return static.spread, static.conflictor
    return _with_goal_counts(
        pool,
        params,
        options,
        goal_rows=goal_rows,
        truth=truth,
        spread_on=spread_on,
        successor=static.successor,
    )


def _plain_plan(
    active: ActiveState, goals: Mapping[str, Goal], params: Parameters, options: MaesOptions
) -> ArrayPlan:
    """`_make_plan` without OR entries or graded observations, in as few array
    operations as it takes (a decision's fixed cost): the masks are slices of one
    gather (`LinkPool.probe`), an unmet entry is a false row, t(e) is 1."""
    compiled = _compiled_inputs(active, goals, params, options)
    if compiled is not None:
        return _compiled_plan(active, *compiled, params)
    static = _static(active.pool, params, options)
    pool, truth, probed = active.pool, active.truth, active.probed
    rows, conflicts = len(pool.pre_prop), len(pool.conflictor.prop)
    env_on = probed[:rows]
    conflict_on = probed[rows : rows + conflicts]
    env = static.environment * env_on
    if static.environment_weight is not None:
        env *= static.environment_weight
    goal_rows = _goal_rows(pool, goals, params, options)
    goal_on = goal_rows.on(truth)
    external = _sums(
        goal_rows.targets, np.concatenate((env, goal_rows.amount * goal_on)), len(pool.names)
    )
    split = pool.spread_family.split
    spread_on = np.empty(2 * split, np.bool_)
    pred_on = spread_on[:split]
    np.logical_not(probed[rows + conflicts :], out=pred_on)
    np.logical_and(pred_on, active.executable.take(pool.predecessor.target), out=spread_on[split:])
    s_coef, c_coef = _link_coefficients(
        pool,
        params,
        options,
        static=static,
        goal_rows=goal_rows,
        truth=truth,
        spread_on=spread_on,
        conflict_on=conflict_on,
    )
    return _finish_plan(
        pool,
        external=external,
        env=env,
        env_on=env_on,
        goal_rows=goal_rows,
        goal_on=goal_on,
        spread_on=spread_on,
        s_coef=s_coef,
        conflict_on=conflict_on,
        c_coef=c_coef,
    )


def _compiled_inputs(
    active: ActiveState, goals: Mapping[str, Goal], params: Parameters, options: MaesOptions
) -> tuple[_GoalRows, _Static] | None:
    """The goal rows and coefficients the compiled loops read, when they take this state
    and these options (no OR entries, no graded observations, coefficients fixed by the
    behaviour set), else None."""
    if active.entry_met is not None or active.degree is not None or not kernels.available():
        return None
    static = _static(active.pool, params, options)
    if static.spread is None or static.conflictor is None:
        return None
    return _goal_rows(active.pool, goals, params, options), static


def _compiled_plan(
    active: ActiveState, goal_rows: _GoalRows, static: _Static, params: Parameters
) -> ArrayPlan:
    """`_plain_plan` in one compiled loop (`kernels.plan`); the same masks and sums, in
    the same order."""
    pool = active.pool
    spread, conflictor = static.spread, static.conflictor
    assert spread is not None and conflictor is not None
    pred, con = pool.predecessor, pool.conflictor
    (
        external,
        env,
        env_on,
        goal_on,
        spread_on,
        spread_weight,
        conflict_on,
        pair_coefficient,
        pair_active,
        mutual,
    ) = kernels.plan(
        active.truth,
        active.executable,
        pool.pre_owner,
        pool.pre_prop,
        static.weighted_environment,
        goal_rows.receiver,
        goal_rows.amount,
        goal_rows.prop,
        goal_rows.protected,
        pred.target,
        pred.prop,
        spread,
        con.prop,
        conflictor,
        pool.conflict_pair,
        pool.pair_reverse,
    )
    if params.gamma == 0 and (spread_on.any() or conflict_on.any()):
        check_gamma(params)
    return ArrayPlan(
        names=pool.names,
        external=external,
        environment=env,
        environment_on=env_on,
        goals=goal_rows,
        goal_on=goal_on,
        spread_on=spread_on,
        spread_coefficient=spread,
        spread_weight=spread_weight,
        conflict_on=conflict_on,
        link_coefficient=conflictor,
        pair_coefficient=pair_coefficient,
        pair_active=pair_active,
        pair_mutual=mutual,
    )


def _finish_plan(
    pool: LinkPool,
    *,
    external: Floats,
    env: Floats,
    env_on: Bools,
    goal_rows: _GoalRows,
    goal_on: Bools,
    spread_on: Bools,
    s_coef: Floats,
    conflict_on: Bools,
    c_coef: Floats,
) -> ArrayPlan:
    """The plan from its rows, with the conflictor pairs worked out: a pair is active when
    one of its links is, mutual when its reverse pair is active too."""
    pairs = len(pool.pair_source)
    pair_coefficient = _sums(pool.conflict_pair, c_coef * conflict_on, pairs)
    pair_active = np.zeros(pairs + 1, np.bool_)  # the last: "no reverse pair"
    np.greater(_sums(pool.conflict_pair, conflict_on, pairs), 0.0, out=pair_active[:pairs])
    mutual = pair_active.take(pool.pair_reverse_or_none)
    mutual &= pair_active[:pairs]
    return ArrayPlan(
        names=pool.names,
        external=external,
        environment=env,
        environment_on=env_on,
        goals=goal_rows,
        goal_on=goal_on,
        spread_on=spread_on,
        spread_coefficient=s_coef,
        spread_weight=s_coef * spread_on,
        conflict_on=conflict_on,
        link_coefficient=c_coef,
        pair_coefficient=pair_coefficient,
        pair_active=pair_active[:pairs],
        pair_mutual=mutual,
    )


def _with_goal_counts(
    pool: LinkPool,
    params: Parameters,
    options: MaesOptions,
    *,
    goal_rows: _GoalRows,
    truth: Bools,
    spread_on: Bools,
    successor: Floats,
) -> tuple[Floats, Floats]:
    """Coefficients of the spreading and conflictor rows when the predecessor family
    divides by MAX(M, G), eq. (4)/(5): G from the active predecessor links, seeded by
    the targets of the goal links made (goals not yet true)."""
    rule = options.rule
    weights = link_weights(params)
    pred, con = pool.predecessor, pool.conflictor
    assert rule.goal_count is not None
    seeds = [receivers for _name, p, receivers in goal_rows.seeds if not truth[p]]
    pred_on = spread_on[: len(pred.source)]
    g = _goal_counts(
        len(pool.names), pred.source[pred_on], pred.target[pred_on], seeds, rule.goal_count
    )
    p_coef = _factor(
        rule.predecessor,
        weights[LinkType.PREDECESSOR],
        np.maximum(pool.add_count[pred.target], g[pred.target]),
    )
    c_coef = _factor(
        rule.predecessor,
        weights[LinkType.CONFLICTOR],
        np.maximum(pool.delete_count[con.target], g[con.target]),
    )
    if rule.by_n:
        p_coef = p_coef / pred.fan
        c_coef = c_coef / _conflictor_fan(pool, options)
    return np.concatenate([p_coef, successor]), c_coef


def _goal_counts(
    count: int, source: Ints, target: Ints, seeds: Sequence[Ints], mode: GoalCount
) -> Ints:
    """G per behaviour over the active predecessor links x → y (y helps x).

    full: every goal that reaches y along predecessor links from a goal link's target
    (`annotation.goals_by_behaviour`); acyclic: goals carried only between strongly
    connected components, never around a loop (`annotation.acyclic_goal_counts`: the
    links inside a component are dropped, which leaves a DAG, and a goal reaches what
    its targets reach in it). `seeds`: per goal whose goal links are made, their targets.

    With scipy's graph routines on one graph that also has a node per goal, linked to
    the goal's targets: its components in one call (a goal's node is a component of its
    own, so its links are kept), then a breadth-first search from each goal's node.
    """
    goals = len(seeds)
    if not goals:
        return np.zeros(count, np.int64)
    size = count + goals
    source = np.concatenate([source, np.repeat(np.arange(count, size), [len(r) for r in seeds])])
    target = np.concatenate([target, *seeds])
    graph = _adjacency(source, target, size)
    if mode is not GoalCount.FULL and len(source) > goals:
        _, label = connected_components(graph, directed=True, connection="strong")
        across = label[source] != label[target]
        graph = _adjacency(source[across], target[across], size)
    reached = [
        breadth_first_order(graph, start, return_predecessors=False)[1:]
        for start in range(count, size)
    ]
    g: Ints = np.bincount(np.concatenate(reached), minlength=size)[:count].astype(np.int64)
    return g


def _adjacency(source: Ints, target: Ints, size: int) -> Any:
    """The directed graph source → target on `size` nodes, as a scipy CSR matrix made
    from its arrays directly: rows by two stable sorts (target, then source), each
    edge once (scipy's strong components do not terminate on repeated entries)."""
    order = _stable_order(target, size)
    order = order[_stable_order(source[order], size)]
    source, target = source[order], target[order]
    first = np.ones(len(order), np.bool_)
    first[1:] = (source[1:] != source[:-1]) | (target[1:] != target[:-1])
    source, target = source[first], target[first]
    start = np.zeros(size + 1, np.int64)
    np.cumsum(np.bincount(source, minlength=size), out=start[1:])
    return csr_matrix((np.ones(len(target)), target, start), shape=(size, size))


class _Contributions(Mapping[str, Mapping[tuple[LinkType, str], float]]):
    """target → (link type, source) → amount of one iteration, worked out on request."""

    def __init__(
        self, plan: Callable[[], ArrayPlan], pool: LinkPool, previous: Floats, taken: Floats
    ) -> None:
        self._make_plan, self._pool = plan, pool
        self._previous, self._taken = previous, taken

    @cached_property
    def _plan(self) -> ArrayPlan:
        return self._make_plan()

    def __getitem__(self, target: str) -> Mapping[tuple[LinkType, str], float]:
        pool = self._pool
        node = pool.position.get(target)
        if node is None:
            raise KeyError(target)
        plan, names = self._plan, self._plan.names
        out: dict[tuple[LinkType, str], float] = {}

        def add(key: tuple[LinkType, str], amount: float) -> None:
            out[key] = out.get(key, 0.0) + amount

        start = int(pool.pre_start[node])
        for i, (_key, label) in enumerate(pool.behaviours[node].pre_items):
            if plan.environment_on[start + i]:
                add((LinkType.ENVIRONMENT, label), float(plan.environment[start + i]))
        goals = plan.goals
        for row in np.flatnonzero(plan.goal_on & (goals.receiver == node)).tolist():
            link_type = LinkType.PROTECTED_GOAL if goals.protected[row] else LinkType.GOAL
            add((link_type, goals.names[goals.goal[row]]), float(goals.amount[row]))
        family, incoming = pool.spread_family, pool.incoming
        rows = incoming.spread[incoming.spread_start[node] : incoming.spread_start[node + 1]]
        rows = rows[plan.spread_on[rows]]
        for s, c, row in zip(
            family.source[rows].tolist(),
            plan.spread_coefficient[rows].tolist(),
            rows.tolist(),
            strict=True,
        ):
            link_type = LinkType.SUCCESSOR if row >= family.split else LinkType.PREDECESSOR
            add((link_type, names[s]), c * float(self._previous[s]))
        mine = incoming.pairs[incoming.pair_start[node] : incoming.pair_start[node + 1]]
        mine = mine[plan.pair_active[mine]]
        for s, amount in zip(
            pool.pair_source[mine].tolist(), self._taken[mine].tolist(), strict=True
        ):
            add((LinkType.CONFLICTOR, names[s]), -amount)
        if not out:
            raise KeyError(target)
        return out

    def _receivers(self) -> list[int]:
        plan, pool = self._plan, self._pool
        nodes = set(plan.goals.receiver[plan.goal_on].tolist())
        nodes.update(pool.pre_owner[plan.environment_on].tolist())
        nodes.update(pool.spread_family.target[plan.spread_on].tolist())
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
        """name → activation, in the pool's order (a copy of `LinkPool.zero_energies`
        updated in place: no resizing of a growing dict)."""
        pool = self.pool
        energies = pool.zero_energies.copy()
        energies.update(zip(pool.names, self.array.tolist(), strict=True))
        return energies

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
        return pool.zero_activation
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
    """(name, ã) of the executable behaviours at or above the threshold: the committed
    ones first (ã = max(a, 0) + bonus), then the others, each in declaration order; what
    `selection.select` scans, found by array arithmetic."""
    pool = active.pool
    energy = activation_array(pool, activation)
    names = pool.names
    first: list[tuple[str, float]] = []
    if bonus and committed:
        energy = energy.copy()
        lifted = np.array([pool.position[name] for name in committed], np.intp)
        lifted.sort()
        energy[lifted] = np.maximum(energy[lifted], 0.0) + bonus
        keep = active.executable[lifted] & (energy[lifted] + tolerance >= threshold)
        first = [(names[i], float(energy[i])) for i in lifted[keep].tolist()]
        energy[lifted] = -np.inf  # scanned first, above (a tie goes to them)
    if kernels.available():
        chosen = kernels.above(energy, active.executable, threshold, tolerance)
    else:
        chosen = np.flatnonzero(active.executable & (energy + tolerance >= threshold))
    return first + [
        (names[i], e) for i, e in zip(chosen.tolist(), energy[chosen].tolist(), strict=True)
    ]


def best_executable(
    active: ActiveState, activation: Mapping[str, float], threshold: float, *, tolerance: float
) -> str | None:
    """`selection.choose` over `candidates` without a commitment bonus: the first
    executable behaviour in declaration order with the highest energy at or above the
    threshold (one compiled scan, the winner's name the only object made)."""
    energy = activation_array(active.pool, activation)
    if kernels.available():
        position = int(kernels.best(energy, active.executable, threshold, tolerance))
        return None if position < 0 else active.pool.names[position]
    found = candidates(active, activation, threshold, committed=(), bonus=0.0, tolerance=tolerance)
    return choose(found, threshold)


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
    """One iteration of `spreading.maes.spread_with_rule` on arrays (module docstring).

    Where the compiled loops take the state (`_compiled_inputs`) and γ ≠ 0, one
    `kernels.step`: the plan stays inside it and is made as arrays only when the
    contributions are read.
    """
    active: ActiveState = view.arrays
    pool, con = active.pool, active.pool.conflictor
    previous = activation_array(pool, activation)
    compiled = None if params.gamma == 0 else _compiled_inputs(active, view.goals, params, options)
    if compiled is not None:
        goal_rows, static = compiled
        pred = pool.predecessor
        new, taken = kernels.step(
            active.truth,
            active.executable,
            pool.pre_owner,
            pool.pre_prop,
            static.weighted_environment,
            goal_rows.receiver,
            goal_rows.amount,
            goal_rows.prop,
            goal_rows.protected,
            pred.source,
            pred.target,
            pred.prop,
            static.spread,
            con.prop,
            con.source,
            con.target,
            static.conflictor,
            pool.conflict_pair,
            pool.pair_source,
            pool.pair_target,
            pool.pair_reverse,
            previous,
            options.maes_conflicts,
            options.conflict_limit is ConflictLimit.LINK,
            options.negative is Negative.CLAMP,
            options.normalise,
            params.pi,
        )
        return SpreadStep(
            activation=ArrayActivation(pool, new),
            contributions=_Contributions(
                partial(plan_arrays, view, params, options), pool, previous, taken
            ),
        )
    plan = plan_arrays(view, params, options)
    names = plan.names
    if kernels.available():
        new, taken = compiled_iteration(pool, plan, previous, params, options)
        return SpreadStep(
            activation=ArrayActivation(pool, new),
            contributions=_Contributions(lambda: plan, pool, previous, taken),
        )
    new = previous + plan.external
    family = pool.spread_family
    if len(family.source):
        new += _sums(family.target, plan.spread_weight * previous[family.source], len(names))
    taken = _taken(pool, plan, previous, options)
    if len(taken):
        new -= _sums(pool.pair_target, taken, len(names))
    if options.negative is Negative.CLAMP:
        new = np.maximum(new, 0.0)
    if options.normalise and len(new):
        total = float(new.sum())
        if total > 0:
            new = new * (params.pi * len(new) / total)
    return SpreadStep(
        activation=ArrayActivation(pool, new),
        contributions=_Contributions(lambda: plan, pool, previous, taken),
    )


def compiled_iteration(
    pool: LinkPool, plan: ArrayPlan, previous: Floats, params: Parameters, options: MaesOptions
) -> tuple[Floats, Floats]:
    """`kernels.iterate` on a plan's arrays: (new activation, taken per pair)."""
    family, con = pool.spread_family, pool.conflictor
    result: tuple[Floats, Floats] = kernels.iterate(
        previous,
        plan.external,
        family.source,
        family.target,
        plan.spread_weight,
        pool.pair_source,
        pool.pair_target,
        plan.pair_coefficient,
        plan.pair_mutual,
        options.maes_conflicts,
        options.conflict_limit is ConflictLimit.LINK,
        con.source,
        con.target,
        plan.link_coefficient,
        plan.conflict_on,
        pool.conflict_pair,
        options.negative is Negative.CLAMP,
        options.normalise,
        params.pi,
    )
    return result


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
        con = pool.conflictor
        per_link = np.maximum(
            0.0, np.minimum(plan.link_coefficient * previous[con.source], previous[con.target])
        )
        amount = _sums(pool.conflict_pair, per_link * plan.conflict_on, len(a_source))
    else:
        amount = np.maximum(0.0, np.minimum(plan.pair_coefficient * a_source, a_target))
    amount *= ~silenced
    return amount
