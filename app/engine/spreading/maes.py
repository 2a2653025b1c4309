"""Maes' activation spreading (§2.2.4.2.3, §2.2.4.2.4; Maes 1989), parameterised by a division rule.

`spread_maes` is one iteration of Maes' algorithm. `tyrrell` and `goal_division` are the
same algorithm with another division rule (table 2-1, eq. (2)–(5)), so the algorithm is
written once here, as `spread_with_rule`, and each strategy supplies its `DivisionRule`.

One iteration, every amount computed from the previous activation α(t−1) (synchronous
update, Maes 1989, "Mathematical model"):

- input from the state, per environment link X → A:  φ / (N · M),
  N = behaviours sharing precondition X, M = #pre(A);
- input from the goals, per goal link Y → A:  γ · m(Y) / (N · M),
  N = behaviours achieving Y, M = #add(A), m(Y) the goal's motivation;
- taken away by protected goals, per protected-goal link Y → A:  δ · m(Y) / (N · M),
  N = behaviours deleting Y, M = #del(A);
- forward spreading, per successor link A → B (A executable):  α(A) · (φ/γ) / (N · M),
  N = behaviours needing the proposition, M = #pre(B);
- backward spreading, per predecessor link A → B:  α(A) · (γ/γ) / (N · M), eq. (1),
  N = behaviours achieving the proposition, M = #add(B);
- conflictor inhibition, per conflictor link A → B:  α(A) · (δ/γ) / (N · M),
  N = behaviours deleting the proposition, M = #del(B), summed over the links from A
  to B and then limited by Maes' conflict rule (below);
- α(t) = α(t−1) + the inputs above, then every activation is scaled so that the mean
  over the behaviours is π (§2.2.4.2.3 step 3).

"Divided by N and M" is the division rule; `DivisionRule` switches each part of it
(table 2-1): division by N on or off, and division by M, per link family (successor
and environment / goal and protected goal / predecessor and conflictor), on, off or
averaged, ½(x + x/M), eq. (2)/(3); with `goal_count` set, the predecessor family divides
by MAX(M, G) instead of M, eq. (4)/(5).

Maes' conflict rule (Maes 1989, "Mathematical model", the definition of what module x
takes away from module y; the thesis does not state it): x takes away from y at most
y's own activation α(y, t−1), so one conflictor never drives a behaviour below zero,
and when x and y are conflictors of each other only the one with the higher activation
inhibits the other (neither does when they are equal), which keeps two mutual
conflictors from silencing each other. Option ``conflict_rule: "plain"`` drops both
limits and subtracts the divided amount as it is (the thesis' reading, §2.2.4.2.4).

Deliberate choices where the sources leave room:

- N counts the links actually made: the links of that type leaving the source for the
  same proposition (compared normalised). For environment, goal and protected-goal
  links this is Maes' #M(j), #A(j), #U(j); between behaviours it leaves the source
  itself out (Maes counts every module), because the network has no self-links
  (§2.2.4.2, `links.build_links`).
- M is the receiver's list length (Maes' #c, #a, #d) for links made from propositions;
  for explicitly given links (§4.2, §4.3), which have no lists, it is the receiver's
  number of incoming links of that type ("number of inputs of a given type",
  §2.2.4.2.4).
- The link set is authoritative: that only executable behaviours spread forward and
  only non-executable ones backward is part of the link definitions
  (`links.build_links`); explicitly given links are followed as given.
- Under Maes' conflict rule inhibition is never negative: a source with negative
  activation (possible after protected-goal input) takes nothing away, rather than
  adding (the "plain" rule subtracts the amount whatever its sign).
- Normalisation needs a positive total; when the total activation is zero or negative
  the activations are left unscaled.
- Only the network's behaviour nodes keep an activation; anything else in the
  `activation` passed in is dropped.
- `contributions` are the amounts before normalisation (the energy each link brought);
  they are worked out on request from the previous activation, so recording them costs
  nothing while spreading.

Three readings of Maes (1989, "Mathematical model") where the engine's default differs
from the paper, each an option (`options.MaesOptions`; README "Strategies and options"
says why the defaults stay):

- ``negative_activation``: "keep" (default) or "clamp". Maes defines the activation
  level of a module as a quantity that inhibition can only lower towards zero, so a
  module's level is never negative; "clamp" sets any activation below zero to zero
  before normalising. The engine keeps negative values by default: protected-goal
  input (−δ·m/(N·M)) is subtracted as it is, which tables 4-1 to 4-24 do not exercise.
- ``conflict_limit``: "pair" (default) or "link". Maes' limit — x takes away from y at
  most y's activation — is written per conflictor link in the paper (each term
  min(amount, α(y))); "pair" applies it once to the amount summed over x's conflictor
  links to y.
- ``conflictor_n``: "others" (default) or "all". For conflictor links Maes divides by
  #U(p), the number of modules that delete p, x itself included when x deletes its own
  precondition p; "others" counts the links made (no self-links).

With the three defaults this module agrees with the independent reading of the paper
(issue 10) to 1e-15; with "clamp", "link" and "all" it is that reading.

Options (every strategy built on this module reads them; each division option overrides
one field of the strategy's default `DivisionRule`):

- ``backend`` ("numpy" default, or "python"): the array form of `coefficients` /
  `arrays` for networks built from lists, or this module's per-link loops (the readable
  reference; explicitly given links always use it). Both give the same energies
  (tests/engine/test_backends.py);
- ``negative_activation``, ``conflict_limit``, ``conflictor_n``: see above;

- ``normalise`` (bool, default true): scale to mean π after each iteration;
- ``conflict_rule`` ("maes" default, or "plain"), see above;
- ``divide_by_n`` (bool);
- ``divide_by_m_environment`` ("on" | "off" | "average", or a bool): successor and
  environment links;
- ``divide_by_m_goal``: goal and protected-goal links;
- ``divide_by_m_predecessor``: predecessor and conflictor links;
- ``goal_count`` ("acyclic" | "full" | "none"): divide the predecessor family by
  MAX(M, G), G counted by `links.acyclic_goal_counts` or `links.goals_by_behaviour`;
- ``environment_weights`` ({behaviour: w ≥ 0}, default 1 each; an extension, not in the
  thesis, shared with the energy-transfer strategies, `transfer.environment_weights`):
  the environment input a behaviour receives is multiplied by w (the agent's
  `relevance` setting, §6.5.2, §7.3 item 2).
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from app.engine.coefficients import Plan, m_factor, plan_of
from app.engine.options import (
    GOAL_DIVISION_RULE,
    MAES_RULE,
    TYRRELL_RULE,
    Backend,
    ConflictLimit,
    DivisionRule,
    MaesOptions,
    Negative,
    division_rule,
)
from app.engine.view import NetworkView, Parameters, SpreadStep
from app.engine.vocabulary import LinkType

__all__ = [
    "GOAL_DIVISION_RULE",
    "MAES_RULE",
    "TYRRELL_RULE",
    "DivisionRule",
    "RuleSpreader",
    "division_rule",
    "m_factor",
    "spread_maes",
    "spread_with_rule",
]

_CONFLICTOR = LinkType.CONFLICTOR


class _Contributions(Mapping[str, Mapping[tuple[LinkType, str], float]]):
    """target → (link type, source) → amount of one iteration, worked out on request.

    Every amount is a coefficient of the plan times the previous activation of its
    source (or a constant), so keeping the previous activation is enough to give them.
    """

    def __init__(self, plan: Plan, previous: list[float], taken: list[float]) -> None:
        self._plan = plan
        self._previous = previous
        self._taken = taken
        self._done: dict[str, dict[tuple[LinkType, str], float]] = {}

    def __getitem__(self, target: str) -> Mapping[tuple[LinkType, str], float]:
        done = self._done.get(target)
        if done is not None:
            return done
        plan = self._plan
        position = plan.index.get(target)
        if position is None:
            raise KeyError(target)
        external, spread, conflict = plan.incoming(position)
        if not (external or spread or conflict):
            raise KeyError(target)
        out: dict[tuple[LinkType, str], float] = {}
        for i in external:
            link = plan.ext_links[i]
            key = (link.type, link.source)
            out[key] = out.get(key, 0.0) + plan.ext_amount[i]
        for i in spread:
            link = plan.spread_links[i]
            key = (link.type, link.source)
            amount = plan.spread_coefficient[i] * self._previous[plan.spread_source[i]]
            out[key] = out.get(key, 0.0) + amount
        for i in conflict:
            key = (_CONFLICTOR, plan.nodes[plan.conflict_source[i]])
            out[key] = out.get(key, 0.0) - self._taken[i]
        self._done[target] = out
        return out

    def __iter__(self) -> Iterator[str]:
        nodes = self._plan.nodes
        return (nodes[i] for i in self._plan.receivers())

    def __len__(self) -> int:
        return len(self._plan.receivers())


def conflict_amount(
    coefficient: float,
    parts: list[float],
    a_source: float,
    a_target: float,
    *,
    mutual: bool,
    options: MaesOptions,
) -> float:
    """What source x takes away from target y in one iteration (module docstring).

    plain: Σ c·α(x); Maes: 0 if x and y conflict mutually and α(x) ≤ α(y), else
    max(0, min(Σ c·α(x), α(y))) ("pair") or Σ max(0, min(c·α(x), α(y))) ("link").
    """
    if not options.maes_conflicts:
        return coefficient * a_source
    if mutual and a_source <= a_target:
        return 0.0
    if options.conflict_limit is ConflictLimit.LINK:
        return sum(max(0.0, min(c * a_source, a_target)) for c in parts)
    return max(0.0, min(coefficient * a_source, a_target))


def spread_with_rule(
    view: NetworkView,
    activation: Mapping[str, float],
    params: Parameters,
    options: Mapping[str, Any] | MaesOptions,
    default_rule: DivisionRule,
) -> SpreadStep:
    """One synchronous iteration of Maes' algorithm under a division rule (module docstring).

    α(t) = norm_π(α(t−1) + Σ external inputs + Σ spreading − Σ conflictor inhibition),
    each term divided as `default_rule` (overridden by `options`) says. `options` is the
    mapping of a scenario or its `MaesOptions` (which `BehaviourNetwork` makes once).
    """
    opts = options if isinstance(options, MaesOptions) else MaesOptions.of(options, default_rule)
    if opts.backend is Backend.NUMPY and view.arrays is not None:
        from app.engine.arrays import spread_arrays

        return spread_arrays(view, activation, params, opts)
    plan = plan_of(view, params, opts)
    get = activation.get
    previous = [get(name, 0.0) for name in plan.nodes]
    new = [a + e for a, e in zip(previous, plan.external, strict=True)]
    for source, target, coefficient in zip(
        plan.spread_source, plan.spread_target, plan.spread_coefficient, strict=True
    ):
        new[target] += coefficient * previous[source]
    taken: list[float] = []
    for source, target, coefficient, parts, mutual in zip(
        plan.conflict_source,
        plan.conflict_target,
        plan.conflict_coefficient,
        plan.conflict_parts,
        plan.conflict_mutual,
        strict=True,
    ):
        amount = conflict_amount(
            coefficient, parts, previous[source], previous[target], mutual=mutual, options=opts
        )
        new[target] -= amount
        taken.append(amount)
    if opts.negative is Negative.CLAMP:
        new = [a if a > 0.0 else 0.0 for a in new]
    if opts.normalise and new:
        total = sum(new)
        if total > 0:
            scale = params.pi * len(new) / total
            new = [a * scale for a in new]
    return SpreadStep(
        activation=dict(zip(plan.nodes, new, strict=True)),
        contributions=_Contributions(plan, previous, taken),
    )


@dataclass(frozen=True)
class RuleSpreader:
    """A Maes-family strategy: Maes' algorithm under one default `DivisionRule`.

    maes, tyrrell and goal_division differ only in this rule (table 2-1, eq. (1)–(5)),
    so each is an instance rather than a function of its own. Deterministic (`rng`
    unused).
    """

    rule: DivisionRule

    def __call__(
        self,
        view: NetworkView,
        activation: Mapping[str, float],
        params: Parameters,
        options: Mapping[str, Any] | MaesOptions,
        rng: random.Random,
    ) -> SpreadStep:
        return spread_with_rule(view, activation, params, options, self.rule)

    def options(self, options: Mapping[str, Any]) -> MaesOptions:
        """`options` read once into this strategy's `MaesOptions`."""
        return MaesOptions.of(options, self.rule)


spread_maes = RuleSpreader(MAES_RULE)
"""One iteration of Maes' algorithm (§2.2.4.2.3–2.2.4.2.4, eq. (1); Maes 1989).

Every input divided by N and M: environment φ/(N·M), goal γ·m/(N·M), protected goal
−δ·m/(N·M), successor α·(φ/γ)/(N·M), predecessor α/(N·M), conflictor −α·(δ/γ)/(N·M)
with Maes' conflict rule; then normalised to mean π."""
