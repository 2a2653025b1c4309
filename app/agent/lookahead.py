"""Hybrid look-ahead (Hrabia et al. 2017, RHBP): a symbolic plan adds activation.

Option `planning` = w ≥ 0 (0, the default, is the pure network). Each tick, for every
goal G taking part (most wanted first), the symbolic planner (`app.agent.symbolic`)
searches the robot's *known* behaviours from the current state, never the true map, with
at most `DEFAULT_NODE_BUDGET` expansions per goal; plans are cached while the state, the
known behaviours and the goals stay the same (walking changes none of them), so a tick
usually costs a dictionary look-up.

The behaviour at step k (0 = next) of G's plan gets the extra activation

    a(B) = w · γ · m'(G) · 2^(−k)

(m' the motivation the network sees, γ the goal-link strength: step 0 gets what one goal
link would inject; a find pseudo-step goes to the exploring behaviours). A behaviour on
several plans keeps the largest. The energy is added to the activation the network starts
the tick with, so it spreads along the links like any other input. Because the planner
sees delete lists, it avoids ordering traps: picking up the one thing that feeds the goal
directly, when the hand is then needed for something else first, is not on the plan.
While a plan exists the commitment extension keeps only the plans' next steps and a walk
under way (the agent, `Agent._decide`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from app.agent.symbolic import FIND, Keys, SymbolicModel, SymbolicPlan

DECAY = 0.5
"""The bonus halves with each step further down the plan."""


@dataclass(frozen=True)
class GoalPlan:
    goal: str
    plan: SymbolicPlan | None


@dataclass
class Lookahead:
    """The plan cache and the bonus rule (module docstring)."""

    weight: float
    cache: dict[tuple[object, ...], SymbolicPlan | None] = field(default_factory=dict)
    searches: int = 0

    def plan(
        self, model: SymbolicModel, state: Keys, condition: str, signature: object
    ) -> SymbolicPlan | None:
        key = (state, condition, signature)
        if key not in self.cache:
            if len(self.cache) > 256:
                self.cache.clear()
            self.searches += 1
            self.cache[key] = model.plan(state, [condition])
        return self.cache[key]

    def bonuses(
        self,
        model: SymbolicModel,
        state: Keys,
        goals: Sequence[tuple[str, str, float]],
        *,
        gamma: float,
        explorers: Sequence[str],
        signature: object,
    ) -> tuple[dict[str, float], list[GoalPlan]]:
        """Extra activation per behaviour, and the plans; `goals` are (name, condition,
        motivation seen by the network)."""
        out: dict[str, float] = {}
        plans: list[GoalPlan] = []
        if self.weight <= 0:
            return out, plans
        for name, condition, motivation in sorted(goals, key=lambda g: -g[2]):
            plan = self.plan(model, state, condition, signature)
            plans.append(GoalPlan(name, plan))
            if plan is None:
                continue
            for k, step in enumerate(plan.steps):
                value = self.weight * gamma * motivation * DECAY**k
                targets = list(explorers) if step.startswith(FIND) else [step]
                for b in targets:
                    if value > out.get(b, 0.0):
                        out[b] = value
        return out, plans


def add_bonus(activation: Mapping[str, float], bonus: Mapping[str, float]) -> dict[str, float]:
    """The activation with the look-ahead bonus added (behaviours in `activation` only)."""
    out = dict(activation)
    for name, value in bonus.items():
        out[name] = out.get(name, 0.0) + value
    return out
