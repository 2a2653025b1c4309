"""Coefficient planning for the Maes-family strategies: every link's factor, made once.

A link's coefficient is its weight (§2.2.4.2.4: φ, γ, δ, φ/γ, γ/γ = 1, δ/γ) times the
division-by-M factor of its receiver (table 2-1; eq. (2)–(5)), divided by N when the
rule divides by N; goal inputs also × the goal's motivation m(Y), environment inputs ×
the receiver's `environment_weights` entry, protected-goal inputs negated. Nothing here
depends on the activation, so one plan serves every iteration of a decision.

Two forms of the same numbers:

- `Plan` (the readable reference, backend "python"): per-link lists made from the
  view's link objects (`links.LinkTable`, or explicit links, §4.2, §4.3);
- `arrays.ArrayPlan` (backend "numpy"): index arrays over the behaviours' possible
  links, made once per behaviour set, masked by the state per decision.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from app.engine.annotation import acyclic_goal_counts, goals_by_behaviour
from app.engine.links import LINK_KINDS, Link, LinkFamilies, LinkRows
from app.engine.model import normalise
from app.engine.options import ConflictorFan, DivisionRule, MaesOptions
from app.engine.view import NetworkView, Parameters
from app.engine.vocabulary import Division, GoalCount, LinkType

_ENVIRONMENT = LinkType.ENVIRONMENT
_GOAL = LinkType.GOAL
_PROTECTED = LinkType.PROTECTED_GOAL
_SUCCESSOR = LinkType.SUCCESSOR
_PREDECESSOR = LinkType.PREDECESSOR
_CONFLICTOR = LinkType.CONFLICTOR
BETWEEN_BEHAVIOURS = frozenset((_SUCCESSOR, _PREDECESSOR, _CONFLICTOR))
_GOAL_KIND = LINK_KINDS.index(_GOAL)
_PROTECTED_KIND = LINK_KINDS.index(_PROTECTED)
_CONFLICTOR_KIND = LINK_KINDS.index(_CONFLICTOR)
RECEIVER_LIST = {
    _ENVIRONMENT: "pre",
    _SUCCESSOR: "pre",
    _GOAL: "add",
    _PREDECESSOR: "add",
    _PROTECTED: "delete",
    _CONFLICTOR: "delete",
}
"""The receiver's list whose length is M, per link type (Maes: #c, #a, #d)."""


def m_factor(mode: Division, m: int) -> float:
    """What an input x is multiplied by under the division `mode`, for M = m (m ≥ 1).

    on: 1/M; off: 1; average: ½(1 + 1/M), so x becomes ½(x + x/M), eq. (2)–(5).
    """
    if mode is Division.ON:
        return 1.0 / m
    if mode is Division.OFF:
        return 1.0
    return 0.5 * (1.0 + 1.0 / m)


def link_weights(params: Parameters) -> dict[LinkType, float]:
    """Input multiplier per link type (§2.2.4.2.4): φ, γ, δ, φ/γ, γ/γ = 1, δ/γ.

    Protected goals and conflictors take away: their weights are the amounts taken.
    """
    return {
        _ENVIRONMENT: params.phi,
        _GOAL: params.gamma,
        _PROTECTED: params.delta,
        _SUCCESSOR: params.phi / params.gamma if params.gamma else 0.0,
        _PREDECESSOR: 1.0,
        _CONFLICTOR: params.delta / params.gamma if params.gamma else 0.0,
    }


def check_gamma(params: Parameters) -> None:
    if params.gamma == 0:
        raise ValueError("gamma must be non-zero: links between behaviours weigh φ/γ, γ/γ, δ/γ")


@dataclass
class Plan:
    """The coefficients of one view's links under one `MaesOptions` and `Parameters`.

    Nodes are numbered, so an iteration is arithmetic on lists. Inputs are summed per
    receiver once (`external`); conflictor links are grouped per (source, target) pair
    (Maes' Σ_j), each pair keeping its links' own coefficients for the per-link limit.
    """

    nodes: list[str]
    index: dict[str, int]
    external: list[float]
    """Total input from state, goals and protected goals per node, every iteration."""
    ext_links: list[Link]
    ext_target: list[int]
    ext_amount: list[float]
    spread_links: list[Link]
    spread_source: list[int]
    spread_target: list[int]
    spread_coefficient: list[float]
    conflict_source: list[int]
    conflict_target: list[int]
    conflict_coefficient: list[float]
    """Summed over the links from one source to one target (Maes' Σ_j)."""
    conflict_parts: list[list[float]]
    """The coefficients of each pair's links, in link order."""
    conflict_mutual: list[bool]
    _receivers: list[int] | None = field(default=None, repr=False)

    def incoming(self, node: int) -> tuple[list[int], list[int], list[int]]:
        """Positions of the external, spreading and conflict entries received by `node`.

        A scan of the target lists: a decision asks for one behaviour (the selected),
        so no table of every node's inputs is built.
        """
        return (
            [i for i, t in enumerate(self.ext_target) if t == node],
            [i for i, t in enumerate(self.spread_target) if t == node],
            [i for i, t in enumerate(self.conflict_target) if t == node],
        )

    def receivers(self) -> list[int]:
        """The nodes that receive any input, in node order."""
        if self._receivers is None:
            self._receivers = sorted({*self.ext_target, *self.spread_target, *self.conflict_target})
        return self._receivers


def plan_of(view: NetworkView, params: Parameters, options: MaesOptions) -> Plan:
    """The view's `Plan` for these options and parameters, made once per view."""
    key = (options, params.phi, params.gamma, params.delta)
    cached = view.memo.get("maes.plan")
    if cached is not None and cached[0] == key:
        plan: Plan = cached[1]
        return plan
    plan = make_plan(view, params, options)
    view.memo["maes.plan"] = (key, plan)
    return plan


@dataclass
class _Families:
    """A view's links numbered and grouped: inputs, spreading, conflictors.

    `rows` is the view's `LinkTable` when it has one, else the same `LinkFamilies`
    worked out from the links. `*_m` is M per entry, for links without a `LinkTable`
    (explicit links); with a table M is read from the behaviours' list lengths instead
    (`_Receivers`).
    """

    nodes: list[str]
    index: dict[str, int]
    rows: LinkFamilies
    input_m: list[int] | None = None
    spread_m: list[int] | None = None
    conflict_m: list[int] | None = None


def _families(view: NetworkView) -> _Families:
    """The view's `LinkTable` if it has one for these links, else the same from the links."""
    table = view.table
    if table is not None and len(table) == len(view.links):
        nodes = list(view.order)
        return _Families(nodes=nodes, index={name: i for i, name in enumerate(nodes)}, rows=table)
    return _families_of_links(view)


def _families_of_links(view: NetworkView) -> _Families:
    """`_Families` worked out from the links themselves (explicit links, §4.2, §4.3).

    Nodes are the behaviours in order, then any other node a link names between
    behaviours or as the target of an input. N counts the links of one type leaving
    one source for one proposition; M is the receiver's list length for links made
    from propositions, else its number of incoming links of that type.
    """
    nodes = list(view.order)
    index = {name: i for i, name in enumerate(nodes)}

    def node(name: str) -> int:
        position = index.get(name)
        if position is None:
            position = index[name] = len(nodes)
            nodes.append(name)
        return position

    fan: dict[tuple[LinkType, str, str | None], int] = {}
    in_degree: dict[tuple[LinkType, str], int] = {}
    keys = [_fan_key(link) for link in view.links]
    for link, k in zip(view.links, keys, strict=True):
        fan[k] = fan.get(k, 0) + 1
        k2 = (link.type, link.target)
        in_degree[k2] = in_degree.get(k2, 0) + 1
    rows = LinkFamilies()
    m_of: dict[int, list[int]] = {id(rows.inputs): [], id(rows.spread): [], id(rows.conflict): []}
    code = {t: i for i, t in enumerate(LINK_KINDS)}
    for link, k in zip(view.links, keys, strict=True):
        behaviour = view.behaviours.get(link.target)
        if link.proposition is not None and behaviour is not None:
            lists = {"pre": behaviour.pre_entries, "add": behaviour.add_keys}
            lists["delete"] = behaviour.delete_keys
            m = len(lists[RECEIVER_LIST[link.type]])
        else:
            m = in_degree[(link.type, link.target)]
        family: LinkRows
        if link.type is _CONFLICTOR:
            family = rows.conflict
        elif link.type in BETWEEN_BEHAVIOURS:
            family = rows.spread
        else:
            family = rows.inputs
        source = node(link.source) if family is not rows.inputs else -1
        family.add(link, code[link.type], source, node(link.target), fan[k])
        m_of[id(family)].append(m)
    return _Families(
        nodes=nodes,
        index=index,
        rows=rows,
        input_m=m_of[id(rows.inputs)],
        spread_m=m_of[id(rows.spread)],
        conflict_m=m_of[id(rows.conflict)],
    )


def _fan_key(link: Link) -> tuple[LinkType, str, str | None]:
    """What links sharing one N have in common: type, source and proposition, the latter
    (and an environment link's source, which is the proposition) compared normalised."""
    if link.proposition is None:
        return link.type, link.source, None
    source = normalise(link.source) if link.type is _ENVIRONMENT else link.source
    return link.type, source, normalise(link.proposition)


class _Receivers:
    """weight × division-by-M factor, per link kind and receiving node.

    M is the receiver's list length (or MAX(M, G) for the predecessor family when the
    rule says so); it takes few distinct values, so factors are looked up by M.
    """

    def __init__(
        self, view: NetworkView, families: _Families, params: Parameters, rule: DivisionRule
    ):
        weights = link_weights(params)
        goal_counts = goal_counts_of(view.links, rule.goal_count)
        names = families.nodes
        self._m: list[Sequence[int]] = []
        self._factor: list[_FactorTable] = []
        self._uses_g: list[bool] = []
        self._goal_counts = goal_counts
        self._names = names
        table = view.table
        counts: dict[str, Sequence[int]] = {}
        if table is not None:
            idx = table.index
            counts = {"pre": idx.pre_count, "add": idx.add_count, "delete": idx.delete_count}
        with_g: dict[str, tuple[int, ...]] = {}
        for link_type in LINK_KINDS:
            uses_g = rule.goal_count is not None and link_type in (_PREDECESSOR, _CONFLICTOR)
            attr = RECEIVER_LIST[link_type]
            m_list: Sequence[int] = counts.get(attr, ())
            if uses_g and counts:
                if attr not in with_g:
                    with_g[attr] = tuple(
                        max(m, goal_counts.get(name, 0))
                        for m, name in zip(counts[attr], names, strict=False)
                    )
                m_list = with_g[attr]
            self._m.append(m_list)
            self._uses_g.append(uses_g)
            self._factor.append(_FactorTable(rule.family(link_type), weights[link_type]))

    def of_table(
        self, kinds: Sequence[int], targets: Sequence[int], fans: Sequence[float] | None
    ) -> list[float]:
        """Factors for entries of a `LinkTable` family (M from the list lengths), / N if
        `fans` are given. One comprehension per family: this runs over every link."""
        m_of = self._m
        factor_of = [f.list(m) for f, m in zip(self._factor, m_of, strict=True)]
        if fans is None:
            return [factor_of[k][m_of[k][t]] for k, t in zip(kinds, targets, strict=True)]
        return [factor_of[k][m_of[k][t]] / n for k, t, n in zip(kinds, targets, fans, strict=True)]

    def of_links(
        self, kinds: Sequence[int], targets: Sequence[int], m: Sequence[int]
    ) -> list[float]:
        """Factors for entries whose M is given per entry (explicit links)."""
        goal_counts, names = self._goal_counts, self._names
        out = []
        for kind, target, m_given in zip(kinds, targets, m, strict=True):
            m_entry = (
                max(m_given, goal_counts.get(names[target], 0)) if self._uses_g[kind] else m_given
            )
            out.append(self._factor[kind].at(m_entry))
        return out


def conflictor_fans(view: NetworkView, rows: LinkRows, fan: ConflictorFan) -> list[int]:
    """N of each conflictor link x → y for p: the links made (others), or with x itself
    counted when x deletes p too (``conflictor_n: "all"``, Maes' #U(p))."""
    if fan is ConflictorFan.OTHERS:
        return rows.fan
    out = []
    for link, n in zip(rows.links, rows.fan, strict=True):
        source = view.behaviours.get(link.source)
        own = (
            source is not None
            and link.proposition is not None
            and normalise(link.proposition) in source.delete_keys
        )
        out.append(n + 1 if own else n)
    return out


def make_plan(view: NetworkView, params: Parameters, options: MaesOptions) -> Plan:
    """Every link's coefficient, split by what an iteration does with it (module docstring)."""
    if any(link.type in BETWEEN_BEHAVIOURS for link in view.links):
        check_gamma(params)
    rule = options.rule
    weights = options.weights
    f = _families(view)
    rows = f.rows
    receivers = _Receivers(view, f, params, rule)

    def coefficients(family: LinkRows, fans: Sequence[int], m: list[int] | None) -> list[float]:
        if m is None:
            return receivers.of_table(family.kind, family.target, fans if rule.by_n else None)
        values = receivers.of_links(family.kind, family.target, m)
        if rule.by_n:
            values = [v / n for v, n in zip(values, fans, strict=True)]
        return values

    inputs = rows.inputs
    ext_amount = coefficients(inputs, inputs.fan, f.input_m)
    ext_links, ext_target = inputs.links, inputs.target
    goals = view.goals
    degree = view.state.degree if view.state.degrees else None
    kept: list[int] = []
    for position, kind in enumerate(inputs.kind):
        if kind in (_GOAL_KIND, _PROTECTED_KIND):
            goal = goals.get(ext_links[position].source)
            if goal is not None:
                if not goal.takes_part:
                    continue  # an explicit link from a goal that takes no part
                ext_amount[position] *= goal.motivation
            if kind == _PROTECTED_KIND:
                ext_amount[position] = -ext_amount[position]
        else:
            if weights:
                ext_amount[position] *= weights.get(f.nodes[inputs.target[position]], 1.0)
            if degree is not None:  # graded observations: φ·d(X)/(N·M)
                ext_amount[position] *= degree(ext_links[position].source)
        kept.append(position)
    if len(kept) != len(ext_amount):
        ext_links = [ext_links[i] for i in kept]
        ext_target = [ext_target[i] for i in kept]
        ext_amount = [ext_amount[i] for i in kept]
    external = [0.0] * len(f.nodes)
    for target, amount in zip(ext_target, ext_amount, strict=True):
        external[target] += amount
    conflict = rows.conflict
    conflict_amount = coefficients(
        conflict, conflictor_fans(view, conflict, options.conflictor_fan), f.conflict_m
    )
    pairs: dict[tuple[int, int], list[float]] = {}
    for pair_source, pair_target, amount in zip(
        conflict.source, conflict.target, conflict_amount, strict=True
    ):
        pairs.setdefault((pair_source, pair_target), []).append(amount)
    spread = rows.spread
    return Plan(
        nodes=f.nodes,
        index=f.index,
        external=external,
        ext_links=ext_links,
        ext_target=ext_target,
        ext_amount=ext_amount,
        spread_links=spread.links,
        spread_source=spread.source,
        spread_target=spread.target,
        spread_coefficient=coefficients(spread, spread.fan, f.spread_m),
        conflict_source=[s for s, _ in pairs],
        conflict_target=[t for _, t in pairs],
        conflict_coefficient=[sum(parts) for parts in pairs.values()],
        conflict_parts=list(pairs.values()),
        conflict_mutual=[(t, s) in pairs for s, t in pairs],
    )


def goal_counts_of(links: tuple[Link, ...], goal_count: GoalCount | None) -> Mapping[str, int]:
    """G per behaviour, as `goal_count` says (empty when the rule does not use G)."""
    if goal_count is GoalCount.ACYCLIC:
        return acyclic_goal_counts(links)
    if goal_count is GoalCount.FULL:
        return {name: len(gs) for name, gs in goals_by_behaviour(links).items()}
    return {}


class _FactorTable:
    """weight × `m_factor` of one division mode, memoised by M (M takes few values)."""

    __slots__ = ("_mode", "_values", "_weight")

    def __init__(self, mode: Division, weight: float) -> None:
        self._mode = mode
        self._weight = weight
        self._values: dict[int, float] = {}

    def at(self, m: int) -> float:
        value = self._values.get(m)
        if value is None:
            value = self._values[m] = self._weight * m_factor(self._mode, max(m, 1))
        return value

    def list(self, ms: Sequence[int]) -> list[float]:
        """The factors for M = 0 … max(ms), as a list indexed by M."""
        return [self.at(m) for m in range(max(ms, default=0) + 1)]
