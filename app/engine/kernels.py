"""Compiled loops for the numpy backend's plain path (`arrays._plain_plan`), via numba.

A plain decision (no OR entries, no graded observations, coefficients fixed by the
behaviour set: `maes`, `tyrrell`) is about thirty small array operations in numpy. Each
pays numpy's dispatch, and right after other work (the simulator's tick, another
network) each pays it with cold caches: at 1 000 behaviours that fixed cost is most of a
decision (README, "Warm and cold caches"). Here the same arithmetic is three loops over
the pool's rows, compiled once per machine (numba's cache, next to this file):

- `activate`: the truth vector of a state and the executable behaviours;
- `plan`: the masks and sums of `arrays.ArrayPlan` (which links the state makes, the
  external input e per behaviour, the conflictor pairs' coefficients and mutual pairs);
- `iterate`: α' = α + e + Σ_spread c·α(source) − Σ_pair taken, then the clamp and
  norm_π of `spreading.maes.spread_with_rule`.

Every sum is taken in the order `np.bincount` takes it (row order per receiver, each
family summed apart and then added), so energies equal the numpy path's bit for bit,
except the normalising total (numpy sums pairwise; here in order: ≤ 1e-15 relative).

Without numba (`available()` is False) or inside `disabled()` the numpy backend uses its
array operations; tests run both against the python reference.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

_state = threading.local()
_OFF = os.environ.get("DBN_KERNELS", "1").strip().lower() in {"0", "off", "false", "no"}
"""``DBN_KERNELS=0`` turns the compiled loops off for the process (to compare)."""
_compiled: dict[str, Callable[..., Any]] = {}
_lock = threading.Lock()
_numba: list[Any] = []
"""numba's `njit`, imported on first use (importing numba takes about half a second)."""


def _njit() -> Any:
    if not _numba:
        compiler: Any = None
        try:
            from numba import njit

            compiler = njit
        except ImportError:  # pragma: no cover - numba is a dependency
            pass
        _numba.append(compiler)
    return _numba[0]


def available() -> bool:
    """Whether decisions use the compiled loops: numba installed, not turned off."""
    if _OFF or getattr(_state, "off", False):
        return False
    return _njit() is not None


@contextmanager
def disabled() -> Iterator[None]:
    """Within the block (this thread), the numpy backend uses array operations only."""
    before = getattr(_state, "off", False)
    _state.off = True
    try:
        yield
    finally:
        _state.off = before


def _compile(function: Callable[..., Any]) -> Callable[..., Any]:
    """`function` compiled on its first call (numba's cache next to this file, or its
    user-wide cache when this directory cannot be written)."""
    name = function.__name__

    def call(*args: Any) -> Any:
        compiled = _compiled.get(name)
        if compiled is None:
            with _lock:
                compiled = _compiled.get(name)
                if compiled is None:
                    compiled = _compiled[name] = _njit()(cache=True, nogil=True)(function)
        return compiled(*args)

    call.__doc__ = function.__doc__
    return call


def warm() -> None:
    """Compile (or load from the cache) every loop, on a network of one behaviour: what a
    process's first decision would otherwise wait for (about a second when compiling)."""
    if not available():
        return
    ints, none = np.zeros(1, np.int64), np.zeros(0, np.int64)
    truth, executable = activate(none, 2, ints, ints, ints)
    floats, bools = np.zeros(1), np.zeros(1, np.bool_)
    made = plan(
        truth,
        executable,
        ints,
        ints,
        floats,
        ints,
        floats,
        ints,
        bools,
        ints,
        ints,
        np.zeros(2),
        ints,
        floats,
        ints,
        ints,
    )
    iterate(
        floats,
        floats,
        none,
        none,
        np.zeros(0),
        ints,
        ints,
        floats,
        bools,
        True,
        False,
        ints,
        ints,
        floats,
        bools,
        ints,
        False,
        True,
        20.0,
    )
    above(made[0], executable, 0.0, 0.0)


@_compile
def _activate(true_index, slots, pre_owner, pre_prop, pre_rows):  # type: ignore[no-untyped-def]
    """(truth per proposition, executable per behaviour): a behaviour is executable when
    all its precondition rows are true (§2.2.4.2.3; no OR entries here)."""
    truth = np.zeros(slots, np.bool_)
    for i in range(true_index.shape[0]):
        truth[true_index[i]] = True
    count = pre_rows.shape[0]
    met = np.zeros(count, np.int64)
    for r in range(pre_prop.shape[0]):
        if truth[pre_prop[r]]:
            met[pre_owner[r]] += 1
    executable = np.empty(count, np.bool_)
    for b in range(count):
        executable[b] = met[b] == pre_rows[b]
    return truth, executable


@_compile
def _plan(  # type: ignore[no-untyped-def]  # noqa: PLR0917 - numba takes positional arrays
    truth,
    executable,
    pre_owner,
    pre_prop,
    environment,
    goal_receiver,
    goal_amount,
    goal_prop,
    goal_protected,
    pred_target,
    pred_prop,
    spread_coefficient,
    con_prop,
    con_coefficient,
    conflict_pair,
    pair_reverse,
):
    """The state's masks and sums: environment X → A per true precondition, goal links
    while the goal is false and protected-goal links while it is true, a predecessor
    row while its proposition is false (its mirrored successor row also from an
    executable source), a conflictor row while its proposition is true; per pair Σ of
    its active rows' coefficients, active, mutual (its reverse pair active too)."""
    count = executable.shape[0]
    rows = pre_prop.shape[0]
    external = np.zeros(count)
    env = np.empty(rows)
    env_on = np.empty(rows, np.bool_)
    for r in range(rows):
        on = truth[pre_prop[r]]
        env_on[r] = on
        env[r] = environment[r] * on
        external[pre_owner[r]] += env[r]
    goal_on = np.empty(goal_prop.shape[0], np.bool_)
    for r in range(goal_prop.shape[0]):
        on = truth[goal_prop[r]] == goal_protected[r]
        goal_on[r] = on
        external[goal_receiver[r]] += goal_amount[r] * on
    split = pred_prop.shape[0]
    spread_on = np.empty(2 * split, np.bool_)
    spread_weight = np.empty(2 * split)
    for i in range(split):
        on = not truth[pred_prop[i]]
        spread_on[i] = on
        spread_weight[i] = spread_coefficient[i] * on
        back = on and executable[pred_target[i]]
        spread_on[split + i] = back
        spread_weight[split + i] = spread_coefficient[split + i] * back
    pairs = pair_reverse.shape[0]
    conflict_on = np.empty(con_prop.shape[0], np.bool_)
    pair_coefficient = np.zeros(pairs)
    pair_active = np.zeros(pairs, np.bool_)
    for r in range(con_prop.shape[0]):
        on = truth[con_prop[r]]
        conflict_on[r] = on
        pair_coefficient[conflict_pair[r]] += con_coefficient[r] * on
        if on:
            pair_active[conflict_pair[r]] = True
    mutual = np.empty(pairs, np.bool_)
    for q in range(pairs):
        back = pair_reverse[q]
        mutual[q] = pair_active[q] and back >= 0 and pair_active[back]
    return (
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
    )


@_compile
def _iterate(  # type: ignore[no-untyped-def]  # noqa: PLR0917 - numba takes positional arrays
    previous,
    external,
    family_source,
    family_target,
    spread_weight,
    pair_source,
    pair_target,
    pair_coefficient,
    pair_mutual,
    maes_conflicts,
    per_link,
    con_source,
    con_target,
    con_coefficient,
    conflict_on,
    conflict_pair,
    clamp,
    normalise,
    pi,
):
    """One iteration (`arrays.spread_arrays`): (new activation, taken per pair).

    Maes' conflict rule: a pair x → y takes max(0, min(c·α(x), α(y))) (per link and
    summed with ``per_link``), nothing when the reverse pair is active and α(x) ≤ α(y);
    the plain rule takes c·α(x).
    """
    count = previous.shape[0]
    new = previous + external
    spread = np.zeros(count)
    for i in range(family_source.shape[0]):
        spread[family_target[i]] += spread_weight[i] * previous[family_source[i]]
    for b in range(count):
        new[b] += spread[b]
    pairs = pair_source.shape[0]
    taken = np.empty(pairs)
    if per_link and maes_conflicts:
        taken[:] = 0.0
        for r in range(con_source.shape[0]):
            amount = min(con_coefficient[r] * previous[con_source[r]], previous[con_target[r]])
            taken[conflict_pair[r]] += max(0.0, amount) * conflict_on[r]
    for q in range(pairs):
        a_source = previous[pair_source[q]]
        if not maes_conflicts:
            taken[q] = pair_coefficient[q] * a_source
            continue
        a_target = previous[pair_target[q]]
        if not per_link:
            taken[q] = max(0.0, min(pair_coefficient[q] * a_source, a_target))
        if pair_mutual[q] and a_source <= a_target:
            taken[q] = 0.0
    drained = np.zeros(count)
    for q in range(pairs):
        drained[pair_target[q]] += taken[q]
    for b in range(count):
        new[b] -= drained[b]
        if clamp and new[b] < 0.0:
            new[b] = 0.0
    if normalise and count:
        total = 0.0
        for b in range(count):
            total += new[b]
        if total > 0:
            factor = pi * count / total
            for b in range(count):
                new[b] *= factor
    return new, taken


@_compile
def _above(energy, executable, threshold, tolerance):  # type: ignore[no-untyped-def]
    """Positions of the executable behaviours with energy + tolerance ≥ threshold."""
    chosen = np.empty(energy.shape[0], np.int64)
    found = 0
    for b in range(energy.shape[0]):
        if executable[b] and energy[b] + tolerance >= threshold:
            chosen[found] = b
            found += 1
    return chosen[:found]


activate = _activate
plan = _plan
iterate = _iterate
above = _above
