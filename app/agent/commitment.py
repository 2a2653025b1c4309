"""The commitment extension's choice of committed behaviours, C(t) (`app.agent.agent`).

One rule for every network the robot runs: the top-level network and each sub-network
of a high-level behaviour (`app.agent.hierarchy`) keep an `Intention` of their own.

C(t) = {b(t−1)} while b(t−1)'s multi-step action is under way (`moving`); otherwise,
after a successful b(t−1), the behaviours that b(t−1) has just enabled:
C(t) = {x executable now, not executable at t−1, pre(x) ∩ add(b(t−1)) ≠ ∅}, except one
that reverses b(t−1) (`undoes`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from app.engine.model import Behaviour, WorldState
from app.sim.world import Action, ActionType, StepResult


@dataclass
class Intention:
    """What the commitment extension remembers of one network between ticks."""

    behaviour: str | None = None
    ok: bool = False
    moving: bool = False
    executable: frozenset[str] = frozenset()


def undoes(x: Behaviour, done: Behaviour) -> bool:
    """Whether x reverses `done`: it deletes some of what `done` added and adds back some of
    what `done` deleted, one of the two entirely (Put down after Pick up, Pick up after Put
    down; not Mix after Add Sugar, which keeps Sugar). Committing to it would loop."""
    takes_back = done.add_keys & x.delete_keys and done.delete_keys & x.add_keys
    return bool(takes_back) and (done.add_keys <= x.delete_keys or done.delete_keys <= x.add_keys)


def committed_behaviours(
    last: Intention,
    behaviours: Sequence[Behaviour],
    state: WorldState,
    known: Callable[[str], Behaviour | None],
) -> list[str]:
    """C(t) of the module docstring for one network; `known` finds b(t−1) when it has left
    the network."""
    if last.behaviour is None or not last.ok:
        return []
    by_name = {b.name: b for b in behaviours}
    if last.moving:
        return [last.behaviour] if last.behaviour in by_name else []
    done = by_name.get(last.behaviour) or known(last.behaviour)
    if done is None:
        return []
    return [
        b.name
        for b in behaviours
        if b.name not in last.executable
        and b.is_executable(state)
        and b.pre_keys & done.add_keys
        and not undoes(b, done)
    ]


def under_way(action: Action | None, result: StepResult) -> bool:
    """Whether a behaviour's multi-step action goes on: a go to that moved and has path
    left; an explore that moved while unexplored cells remain and no new object came into
    view."""
    if action is None or not result.moved:
        return False
    if action.type is ActionType.GO_TO:
        return bool(result.state.path)
    if action.type is ActionType.EXPLORE:
        return result.state.unexplored and not result.state.seen
    return False
