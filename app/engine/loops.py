"""The compiled loops themselves (numba), imported by `kernels` on first use.

Each is compiled when first called (numba's cache next to this file, or its user-wide
cache when this directory cannot be written). `step` is `plan` then `iterate` in one
call: a decision's first iteration without handing the plan's arrays back to Python.
"""
# mypy: ignore-errors

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def activate(true_index, slots, pre_owner, pre_prop, pre_rows):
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


@njit(cache=True, nogil=True)
def _goal_on(truth, goal_prop, goal_protected, r):
    """A goal row gives input while its goal is false, a protected-goal row while it is
    true."""
    return truth[goal_prop[r]] == goal_protected[r]


@njit(cache=True, nogil=True)
def _external(  # noqa: PLR0917 - numba takes positional arrays
    truth,
    count,
    pre_owner,
    pre_prop,
    environment,
    goal_receiver,
    goal_amount,
    goal_prop,
    goal_protected,
):
    """e per behaviour: Σ environment X → A over its true precondition rows, then the goal
    rows that give input (`_goal_on`), in row order."""
    external = np.zeros(count)
    for r in range(pre_prop.shape[0]):
        external[pre_owner[r]] += environment[r] * truth[pre_prop[r]]
    for r in range(goal_prop.shape[0]):
        external[goal_receiver[r]] += goal_amount[r] * _goal_on(truth, goal_prop, goal_protected, r)
    return external


@njit(cache=True, nogil=True)
def _pairs(truth, con_prop, con_coefficient, conflict_pair, pair_reverse):
    """Per conflictor row whether it is active (its proposition true); per pair Σ of its
    active rows' coefficients, active, mutual (its reverse pair active too)."""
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
    return conflict_on, pair_coefficient, pair_active, mutual


@njit(cache=True, nogil=True)
def plan(  # noqa: PLR0917 - numba takes positional arrays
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
    executable source), and the conflictor rows and pairs of `_pairs`."""
    external = _external(
        truth,
        executable.shape[0],
        pre_owner,
        pre_prop,
        environment,
        goal_receiver,
        goal_amount,
        goal_prop,
        goal_protected,
    )
    rows = pre_prop.shape[0]
    env = np.empty(rows)
    env_on = np.empty(rows, np.bool_)
    for r in range(rows):
        env_on[r] = truth[pre_prop[r]]
        env[r] = environment[r] * env_on[r]
    goal_on = np.empty(goal_prop.shape[0], np.bool_)
    for r in range(goal_prop.shape[0]):
        goal_on[r] = _goal_on(truth, goal_prop, goal_protected, r)
    split = pred_prop.shape[0]
    spread_on = np.empty(2 * split, np.bool_)
    spread_weight = np.empty(2 * split)
    for i in range(split):
        on = not truth[pred_prop[i]]
        back = on and executable[pred_target[i]]
        spread_on[i] = on
        spread_weight[i] = spread_coefficient[i] * on
        spread_on[split + i] = back
        spread_weight[split + i] = spread_coefficient[split + i] * back
    conflict_on, pair_coefficient, pair_active, mutual = _pairs(
        truth, con_prop, con_coefficient, conflict_pair, pair_reverse
    )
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


@njit(cache=True, nogil=True)
def iterate(  # noqa: PLR0917 - numba takes positional arrays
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
    """One iteration on a plan's arrays (`arrays.spread_arrays`): (new activation, taken
    per pair)."""
    count = previous.shape[0]
    new = previous + external
    spread = np.zeros(count)
    for i in range(family_source.shape[0]):
        spread[family_target[i]] += spread_weight[i] * previous[family_source[i]]
    for b in range(count):
        new[b] += spread[b]
    taken = _drain(
        new,
        previous,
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
    )
    _finish(new, clamp, normalise, pi)
    return new, taken


@njit(cache=True, nogil=True)
def _drain(  # noqa: PLR0917 - numba takes positional arrays
    new,
    previous,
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
):
    """Subtract from `new` what each conflictor pair takes, and return it per pair.

    Maes' conflict rule: a pair x → y takes max(0, min(c·α(x), α(y))) (per link and
    summed with ``per_link``), nothing when the reverse pair is active and α(x) ≤ α(y);
    the plain rule takes c·α(x).
    """
    count = previous.shape[0]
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
    return taken


@njit(cache=True, nogil=True)
def _finish(new, clamp, normalise, pi):
    """In place: the clamp at 0, then norm_π (Σ = π·n)."""
    count = new.shape[0]
    if clamp:
        for b in range(count):
            if new[b] < 0.0:  # noqa: PLR1730 - max() would change NaN
                new[b] = 0.0
    if normalise and count:
        total = 0.0
        for b in range(count):
            total += new[b]
        if total > 0:
            factor = pi * count / total
            for b in range(count):
                new[b] *= factor


@njit(cache=True, nogil=True)
def above(energy, executable, threshold, tolerance):
    """Positions of the executable behaviours with energy + tolerance ≥ threshold."""
    chosen = np.empty(energy.shape[0], np.int64)
    found = 0
    for b in range(energy.shape[0]):
        if executable[b] and energy[b] + tolerance >= threshold:
            chosen[found] = b
            found += 1
    return chosen[:found]


@njit(cache=True, nogil=True)
def best(energy, executable, threshold, tolerance):
    """Position of `selection.choose`'s pick among the executable behaviours (-1: none):
    in order, energy + tolerance ≥ threshold, and above the best so far by more than
    the tolerance (a tie goes to the earlier)."""
    chosen = -1
    best_energy = -np.inf
    for b in range(energy.shape[0]):
        if not executable[b]:
            continue
        e = energy[b]
        if e + tolerance >= threshold and e > best_energy + tolerance:
            chosen, best_energy = b, e
    return chosen


@njit(cache=True, nogil=True)
def step(  # noqa: PLR0917 - numba takes positional arrays
    truth,
    executable,
    pre_owner,
    pre_prop,
    environment,
    goal_receiver,
    goal_amount,
    goal_prop,
    goal_protected,
    pred_source,
    pred_target,
    pred_prop,
    spread_coefficient,
    con_prop,
    con_source,
    con_target,
    con_coefficient,
    conflict_pair,
    pair_source,
    pair_target,
    pair_reverse,
    previous,
    maes_conflicts,
    per_link,
    clamp,
    normalise,
    pi,
):
    """`plan` then `iterate` without the plan's row arrays: (new activation, taken per
    pair), the same sums in the same order. A successor row is its predecessor row
    turned round (`arrays._mirror`), so both are read from the predecessor links."""
    count = executable.shape[0]
    external = _external(
        truth,
        count,
        pre_owner,
        pre_prop,
        environment,
        goal_receiver,
        goal_amount,
        goal_prop,
        goal_protected,
    )
    new = previous + external
    spread = np.zeros(count)
    split = pred_prop.shape[0]
    for i in range(split):
        weight = spread_coefficient[i] * (not truth[pred_prop[i]])
        spread[pred_target[i]] += weight * previous[pred_source[i]]
    for i in range(split):
        back = (not truth[pred_prop[i]]) and executable[pred_target[i]]
        weight = spread_coefficient[split + i] * back
        spread[pred_source[i]] += weight * previous[pred_target[i]]
    for b in range(count):
        new[b] += spread[b]
    conflict_on, pair_coefficient, _active, mutual = _pairs(
        truth, con_prop, con_coefficient, conflict_pair, pair_reverse
    )
    taken = _drain(
        new,
        previous,
        pair_source,
        pair_target,
        pair_coefficient,
        mutual,
        maes_conflicts,
        per_link,
        con_source,
        con_target,
        con_coefficient,
        conflict_on,
        conflict_pair,
    )
    _finish(new, clamp, normalise, pi)
    return new, taken
