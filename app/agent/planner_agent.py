"""The same-knowledge planner agent (`--agent planner`): what a user would pick instead of
a behaviour network.

It senses, reads tags, learns goals and behaviours and acts exactly as the network agent
does (`Agent`), and knows exactly as much: it plans with the symbolic planner of
`app.agent.symbolic` over the *known* behaviours from the current state, never the true
map. Only the decision differs, and it uses no energies:

- the goals taking part, most wanted first (ties: the order they were learned), are
  planned for in turn; the first with a plan is pursued and the plan's first step is
  selected (a find pseudo-step selects an exploring behaviour);
- no goal has a plan: frontier exploration (an executable exploring behaviour), else wait;
- the plan is searched again whenever the state changes, something new is learned or an
  action fails (plans are cached per state and knowledge, so a walk costs nothing).

The tick records and the run summary have the same shape as the network agent's
(`energies` empty), so the two compare seed by seed.
"""

from __future__ import annotations

from app.agent.agent import Agent
from app.agent.lookahead import GoalPlan, Lookahead
from app.agent.symbolic import FIND
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, Decision


class PlannerAgent(Agent):
    """`Agent` with the decision made by re-planning over known behaviours."""

    def _decide(
        self,
        network: BehaviourNetwork,
        behaviours: list[Behaviour],
        goals: list[Goal],
        state: WorldState,
        committed: list[str],
    ) -> Decision:
        executable = frozenset(b.name for b in behaviours if b.is_executable(state))
        explorers = [
            b.name
            for b in behaviours
            if (b.action or {}).get("type") == "explore" and b.name in executable
        ]
        if not isinstance(getattr(self, "_planner", None), Lookahead):
            self._planner = Lookahead(1.0)
        model = self.model(behaviours)
        signature = (self.manager.signature(), frozenset(self.seen_objects), self.failures)
        order = {name: i for i, name in enumerate(self.manager.goals)}
        selected: str | None = None
        self.plans = []
        for goal in sorted(goals, key=lambda g: (-g.motivation, order.get(g.name, 0))):
            plan = self._planner.plan(model, state.keys, goal.condition, signature)
            self.plans.append(GoalPlan(goal.name, plan))
            if plan is None or not plan.steps:
                continue
            step = plan.steps[0]
            if step.startswith(FIND):
                selected = explorers[0] if explorers else None
            else:
                selected = step if step in executable else None
            if selected is not None:
                break
        if selected is None and explorers:
            selected = explorers[0]
        return Decision(
            selected=selected,
            energies={},
            links=(),
            executable=executable,
            threshold=0.0,
            iterations=0,
        )
