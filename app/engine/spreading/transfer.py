"""Energy-transfer rules shared by the `sequential` and `packets` strategies (§4.1, §4.3).

Both strategies move energy along links instead of recomputing every activation from
scratch (Maes, Tyrrell): a behaviour that sends energy loses it, so energy is conserved
along excitatory links. This module holds what they share:

- the external inputs of one iteration (goals, environment, protected goals), eq. (6)
  and (7);
- the fraction of its energy a node sends along one link type, eq. (4), (5) and (8);
- the options both strategies read (link order, firing order) and their validation.

Deliberate divergences from the thesis, each required by its published tables
(see shared/reference/thesis-tables.md):
- external inputs are divided by N (the source's number of links of that type) but not by
  M (the target's number of inputs of that type) that eq. (6)/(7) also name: Bake's 39 in
  table 4-24 needs 6 from each of its two true preconditions, and Move's 120 in tables
  4-6 to 4-9 needs the whole energy of both of its goals;
- G in MAX(M, G) is counted without carrying goal membership around loops
  (`acyclic_goal_counts`): tables 4-1 to 4-5 need G(B8) ≤ 1.
"""

from __future__ import annotations

import random
import threading
from collections import OrderedDict, defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from app.engine.annotation import acyclic_goal_counts
from app.engine.model import live_alternatives
from app.engine.options import environment_weights
from app.engine.view import NetworkView, Parameters
from app.engine.vocabulary import FiringOrder, LinkType

DEFAULT_LINK_ORDER = (LinkType.PREDECESSOR, LinkType.SUCCESSOR, LinkType.CONFLICTOR)
"""Tyrrell's order, used by the thesis' first packet implementation (§4.3.3.2)."""

_TRANSFER_TYPES = frozenset(DEFAULT_LINK_ORDER)
_INPUT_TYPES = (LinkType.GOAL, LinkType.ENVIRONMENT, LinkType.PROTECTED_GOAL)


@dataclass(frozen=True)
class Topology:
    """What the transfer rules need from a network view, computed once per view."""

    goal_counts: Mapping[str, int]
    """G of eq. (4)/(5): goals a behaviour can achieve, not counted around loops."""
    in_degree: Mapping[LinkType, Mapping[str, int]]
    """M of eq. (4)/(5): a node's number of incoming links of each type."""
    behaviours: tuple[str, ...]
    """Every behaviour node: declared ones in order, then any named only by links."""
    goals: tuple[str, ...]
    """Goal nodes in declaration order, then any named only as sources of goal links."""


_TOPOLOGY_MEMO = "transfer.topology"
_PLAN_MEMO = "transfer.plans"
_ORDER_MEMO = "transfer.order"


def topology(view: NetworkView) -> Topology:
    """The view's `Topology`, computed once per view (kept in `view.memo`)."""
    cached = view.memo.get(_TOPOLOGY_MEMO)
    if isinstance(cached, Topology):
        return cached
    in_degree: dict[LinkType, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    behaviours = list(view.order)
    seen = set(behaviours)
    goals = list(view.goals)
    goal_seen = set(goals)
    for link in view.links:
        in_degree[link.type][link.target] += 1
        if link.type in _TRANSFER_TYPES:
            for node in (link.source, link.target):
                if node not in seen:
                    seen.add(node)
                    behaviours.append(node)
        elif link.type in (LinkType.GOAL, LinkType.PROTECTED_GOAL):
            if link.source not in goal_seen:
                goal_seen.add(link.source)
                goals.append(link.source)
            if link.target not in seen:
                seen.add(link.target)
                behaviours.append(link.target)
    result = Topology(
        goal_counts=acyclic_goal_counts(view.links),
        in_degree={t: dict(d) for t, d in in_degree.items()},
        behaviours=tuple(behaviours),
        goals=tuple(goals),
    )
    view.memo[_TOPOLOGY_MEMO] = result
    return result


Send = tuple[LinkType, tuple[str, ...], float]
"""One link type a node sends along: (type, its targets in link order, send fraction)."""


@dataclass(frozen=True)
class TransferPlan:
    """Everything an iteration needs that depends only on the view, parameters and options."""

    topology: Topology
    link_order: tuple[LinkType, ...]
    sends: Mapping[str, tuple[Send, ...]]
    """node → the link types it sends along, in link order, with targets and fraction."""
    targets: Mapping[LinkType, Mapping[str, tuple[str, ...]]]
    """link type → node → its targets (for packets travelling on)."""
    fractions: Mapping[LinkType, Mapping[str, float]]
    """link type → node → its send fraction (eq. (4), (5), (8))."""
    inputs: Mapping[str, tuple[tuple[LinkType, str, str, float], ...]]
    """external source → its inputs this iteration (`external_inputs`)."""


def transfer_plan(
    view: NetworkView, params: Parameters, options: Mapping[str, Any]
) -> TransferPlan:
    """The `TransferPlan` of a view under `params` and `options`, memoised on the view."""
    types = link_order(options)
    environment = bool(options.get("environment_input", True))
    weights = environment_weights(options)
    plans = view.memo.setdefault(_PLAN_MEMO, {})
    key = (params, types, environment, tuple(sorted(weights.items())))
    cached = plans.get(key)
    if isinstance(cached, TransferPlan):
        return cached
    network_key = (
        view.order,
        tuple((g.name, g.motivation, g.takes_part) for g in view.goals.values()),
        view.links,
        key,
        tuple(sorted(view.state.degrees.items())),
    )
    with _SHARED_LOCK:
        shared = _SHARED_PLANS.get(network_key)
        if shared is not None:
            _SHARED_PLANS.move_to_end(network_key)
    if shared is not None:
        view.memo[_TOPOLOGY_MEMO] = shared.topology
        plans[key] = shared
        return shared
    topo = topology(view)
    targets: dict[LinkType, dict[str, tuple[str, ...]]] = {}
    fractions: dict[LinkType, dict[str, float]] = {}
    sends: dict[str, list[Send]] = defaultdict(list)
    for link_type in types:
        by_node = {
            node: tuple(link.target for link in links)
            for node, links in view.outgoing.get(link_type, {}).items()
        }
        targets[link_type] = by_node
        fractions[link_type] = {
            node: send_fraction(topo, node, link_type, params) for node in by_node
        }
    for node in topo.behaviours:
        for link_type in types:
            outs = targets[link_type].get(node)
            if outs:
                sends[node].append((link_type, outs, fractions[link_type][node]))
    inputs = external_inputs(
        view, params, {"environment_input": environment, "environment_weights": weights}
    )
    plan = TransferPlan(
        topology=topo,
        link_order=types,
        sends={node: tuple(s) for node, s in sends.items()},
        targets=targets,
        fractions=fractions,
        inputs={source: tuple(parts) for source, parts in inputs.items()},
    )
    plans[key] = plan
    with _SHARED_LOCK:
        _SHARED_PLANS[network_key] = plan
        while len(_SHARED_PLANS) > _SHARED_SIZE:
            _SHARED_PLANS.popitem(last=False)
    return plan


_SHARED_PLANS: OrderedDict[tuple[object, ...], TransferPlan] = OrderedDict()
"""Recent plans by everything they depend on: the behaviours (in order), the goals and
their motivations, the active links (type, source, target, proposition, in order), the
parameters, the options read and the state's degrees (graded observations). An agent's
network is rebuilt every tick (§3.4) and often has the very same links as the tick before
(the robot walks, nothing it senses changes): the plan is then reused instead of recomputed."""
_SHARED_SIZE = 16
_SHARED_LOCK = threading.Lock()


class Ledger(Mapping[str, Mapping[tuple[LinkType, str], float]]):
    """Contributions of one iteration: target → (link type, source) → amount.

    Transfers are appended to one flat list while spreading; a target's entries are
    summed only when asked for (a decision reads only the selected behaviour's).
    """

    __slots__ = ("_done", "entries")

    def __init__(self) -> None:
        self.entries: list[tuple[str, LinkType, str, float]] = []
        """(target, link type, source, amount) in the order they happened."""
        self._done: dict[str, dict[tuple[LinkType, str], float]] | None = None

    def add(self, target: str, link_type: LinkType, source: str, amount: float) -> None:
        self.entries.append((target, link_type, source, amount))

    def _grouped(self) -> dict[str, dict[tuple[LinkType, str], float]]:
        if self._done is None:
            done: dict[str, dict[tuple[LinkType, str], float]] = {}
            for target, link_type, source, amount in self.entries:
                parts = done.setdefault(target, {})
                key = (link_type, source)
                parts[key] = parts.get(key, 0.0) + amount
            self._done = done
        return self._done

    def __getitem__(self, target: str) -> Mapping[tuple[LinkType, str], float]:
        if self._done is None:
            parts: dict[tuple[LinkType, str], float] = {}
            for name, link_type, source, amount in self.entries:
                if name == target:
                    key = (link_type, source)
                    parts[key] = parts.get(key, 0.0) + amount
            if not parts:
                raise KeyError(target)
            return parts
        return self._done[target]

    def __iter__(self) -> Iterator[str]:
        return iter(self._grouped())

    def __len__(self) -> int:
        return len(self._grouped())


def link_weight(link_type: LinkType, params: Parameters) -> float:
    """Input multiplier of a link type relative to predecessor links (§2.2.4.2.4, eq. (5)).

    predecessor 1, successor φ/γ, conflictor δ/γ.
    """
    if link_type is LinkType.PREDECESSOR:
        return 1.0
    if params.gamma == 0:
        raise ValueError("gamma must be non-zero for the energy-transfer strategies")
    if link_type is LinkType.SUCCESSOR:
        return params.phi / params.gamma
    if link_type is LinkType.CONFLICTOR:
        return params.delta / params.gamma
    raise ValueError(f"{link_type.value} links do not transfer energy between behaviours")


def send_fraction(topo: Topology, node: str, link_type: LinkType, params: Parameters) -> float:
    """Fraction of a node's energy α it sends along its `link_type` outputs in total.

    I = w · ½(α + α / MAX(M, G)), eq. (4) (predecessor, w = 1), eq. (5) (conflictor,
    w = δ/γ) and eq. (8) (§4.3); successor links use w = φ/γ by the same pattern.
    M is the node's number of incoming links of that type, G the number of goals it can
    achieve; MAX(M, G) is taken at least 1 so a node with neither sends all of it (w = 1).
    The total is split equally over the node's outputs of that type.
    """
    m = topo.in_degree.get(link_type, {}).get(node, 0)
    g = topo.goal_counts.get(node, 0)
    return link_weight(link_type, params) * 0.5 * (1.0 + 1.0 / max(m, g, 1))


def external_inputs(
    view: NetworkView, params: Parameters, options: Mapping[str, Any]
) -> dict[str, list[tuple[LinkType, str, str, float]]]:
    """Energy each external node gives this iteration, by source: (type, source, target, amount).

    goal Y → A: γ · m(Y) / N(Y), eq. (6); environment X → A: φ / N(X), eq. (7), where N
    is the number of links of that type leaving the source (the behaviours sharing the
    goal or the precondition); protected goal Y → A: −δ · m(Y) / N(Y). The division by
    M of eq. (6)/(7) is omitted (see the module docstring). Option
    ``environment_input: false`` switches environment input off (figure 4-14 has none).
    Option ``environment_weights`` ({behaviour: w}, default 1 each; an extension, not in
    the thesis) multiplies the environment input a behaviour receives by w: the agent's
    `relevance` setting uses it so that a goal's motivation scales the situational energy
    of the behaviours serving it as well (§6.5.2, §7.3 item 2). A partly true X (graded
    observations, `WorldState.degree` d in (0, 1)) gives φ · d / N(X); an alternative X
    of an OR entry e gives φ · d / (t(e) · N(X)), (OR-2) of `links`.
    """
    use_environment = bool(options.get("environment_input", True))
    weights = environment_weights(options)
    by_source: dict[str, list[tuple[LinkType, str, str, float]]] = defaultdict(list)
    graded = bool(view.state.degrees) or any(b.alternatives for b in view.behaviours.values())
    for link_type in _INPUT_TYPES:
        if link_type is LinkType.ENVIRONMENT and not use_environment:
            continue
        for source, links in view.outgoing.get(link_type, {}).items():
            if link_type is LinkType.ENVIRONMENT:
                strength = params.phi
            else:
                goal = view.goals.get(source)
                if goal is not None and not goal.takes_part:
                    continue
                motivation = goal.motivation if goal is not None else 1.0
                weight = params.gamma if link_type is LinkType.GOAL else -params.delta
                strength = weight * motivation
            share = strength / len(links)
            if link_type is LinkType.ENVIRONMENT and graded:
                by_source[source].extend(
                    (
                        link_type,
                        source,
                        link.target,
                        _graded_share(view, share, source, link.target)
                        * weights.get(link.target, 1.0),
                    )
                    for link in links
                )
                continue
            if link_type is LinkType.ENVIRONMENT and weights:
                by_source[source].extend(
                    (link_type, source, link.target, share * weights.get(link.target, 1.0))
                    for link in links
                )
                continue
            by_source[source].extend((link_type, source, link.target, share) for link in links)
    return by_source


def _graded_share(view: NetworkView, share: float, source: str, target: str) -> float:
    """φ/N(X) times X's degree, divided by t(e), the alternatives of X's entry in the
    target's preconditions that give input (`links`, (OR-2))."""
    behaviour = view.behaviours.get(target)
    t = 1 if behaviour is None else live_alternatives(behaviour, source, view.state)
    return share * view.state.degree(source) / t


def link_order(options: Mapping[str, Any]) -> tuple[LinkType, ...]:
    """Option ``link_order``: the order in which link types transfer energy (§4.3.3.2).

    A list of "predecessor", "successor", "conflictor" (each at most once); default
    predecessor, successor, conflictor. Types left out do not transfer energy.
    """
    raw = options.get("link_order")
    if raw is None:
        return DEFAULT_LINK_ORDER
    if isinstance(raw, str):
        raw = [part.strip() for part in raw.split(",") if part.strip()]
    if not isinstance(raw, Sequence):
        raise ValueError(f"options.link_order must be a list of link types, got {raw!r}")
    order: list[LinkType] = []
    for item in raw:
        try:
            link_type = LinkType(str(item))
        except ValueError:
            raise ValueError(f"options.link_order: unknown link type {item!r}") from None
        if link_type not in _TRANSFER_TYPES:
            raise ValueError(
                f"options.link_order: {link_type.value} links carry external input, "
                "only predecessor, successor and conflictor can be ordered"
            )
        if link_type in order:
            raise ValueError(f"options.link_order: {link_type.value} given twice")
        order.append(link_type)
    return tuple(order)


def _names(options: Mapping[str, Any], key: str) -> list[str]:
    raw = options.get(key)
    if raw is None:
        return []
    if isinstance(raw, str):
        return [part.strip() for part in raw.split(",") if part.strip()]
    if not isinstance(raw, Sequence) or not all(isinstance(x, str) for x in raw):
        raise ValueError(f"options.{key} must be a list of node names, got {raw!r}")
    return list(raw)


def firing_order(view: NetworkView, options: Mapping[str, Any], rng: random.Random) -> list[str]:
    """The order in which the nodes (goals and behaviours) fire in one iteration (§4.3).

    Options: ``firing`` is "fixed" (default), "random" or "dfs"; ``order`` lists node names.
    - fixed: the nodes of ``order`` as listed (default: goals, then behaviours, in
      declaration order); goals left out fire before them (external nodes first, §4.3),
      behaviours left out after them, in declaration order;
    - random: goals first (external nodes spread first, §4.3), then the behaviours in a
      permutation drawn from the seeded `rng`, a new one every iteration;
    - dfs: the nodes of ``order`` first (default: the goals), then the rest depth-first
      along outgoing predecessor and successor links, "following links to the end of the
      tree and then backtracking" (§4.3), from the roots ``dfs_start`` (if given), the
      goals' targets and then every behaviour in declaration order. With ``order``
      G1, G2, B1, B2, B3, B4 on figure 4-8 this gives B5, B8, B6 as table 4-4.
    """
    topo = topology(view)
    mode = FiringOrder(options.get("firing", FiringOrder.FIXED))
    if mode is FiringOrder.RANDOM:
        behaviours = list(topo.behaviours)
        rng.shuffle(behaviours)
        return [*topo.goals, *behaviours]
    orders: dict[tuple[object, ...], tuple[str, ...]] = view.memo.setdefault(_ORDER_MEMO, {})
    key = (mode, tuple(_names(options, "order")), tuple(_names(options, "dfs_start")))
    cached = orders.get(key)
    if cached is None:
        cached = orders[key] = tuple(_planned_order(view, topo, mode, options))
    return list(cached)


def _planned_order(
    view: NetworkView, topo: Topology, mode: FiringOrder, options: Mapping[str, Any]
) -> list[str]:
    """The fixed or depth-first order of `firing_order` (the same every iteration)."""
    known = set(topo.goals) | set(topo.behaviours)
    listed = _names(options, "order")
    unknown = sorted(set(listed) - known)
    if unknown:
        raise ValueError(f"options.order names unknown nodes: {unknown}")
    if mode is FiringOrder.FIXED:
        prefix = _unique(listed) if listed else [*topo.goals, *topo.behaviours]
        taken = set(prefix)
        goals = [n for n in topo.goals if n not in taken]
        rest = [n for n in topo.behaviours if n not in taken]
        return [*goals, *prefix, *rest]
    prefix = _unique(listed) if listed else list(topo.goals)
    starts = _names(options, "dfs_start")
    unknown = sorted(set(starts) - known)
    if unknown:
        raise ValueError(f"options.dfs_start names unknown nodes: {unknown}")
    order = list(prefix)
    fired = set(order)
    goal_targets = [
        link.target for goal in topo.goals for link in view.out_links(LinkType.GOAL, goal)
    ]
    for root in (*starts, *goal_targets, *topo.behaviours, *topo.goals):
        if root in fired:
            continue
        stack = [root]
        while stack:
            node = stack.pop()
            if node in fired:
                continue
            fired.add(node)
            order.append(node)
            nxt = [
                link.target
                for link_type in (LinkType.PREDECESSOR, LinkType.SUCCESSOR)
                for link in view.out_links(link_type, node)
            ]
            stack.extend(t for t in reversed(nxt) if t not in fired)
    return order


def _unique(names: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(names))
