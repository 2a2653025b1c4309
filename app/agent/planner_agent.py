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
- a walk under way (a go to or an explore step that moved and has not arrived) goes on;
  a plan is followed step by step while each step leads to the state the plan expects;
  it is searched again when the state is not the expected one, something new is learned
  or an action fails (plans are cached per state and knowledge).

The tick records and the run summary have the same shape as the network agent's
(`energies` empty), so the two compare seed by seed.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.agent.agent import Agent
from app.agent.lookahead import GoalPlan, Lookahead
from app.agent.symbolic import FIND, Keys
from app.agent.traps import Veto
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, Decision


@dataclass
class _Route:
    """The plan being followed: its steps and the state each should lead to."""

    signature: object
    steps: list[str]
    states: list[Keys]
    done: int = 0
    """Steps selected so far."""

    def expected(self) -> Keys | None:
        """The state the last selected step should have led to."""
        if self.done == 0 or self.done > len(self.states):
            return None
        return self.states[self.done - 1]


class PlannerAgent(Agent):
    """`Agent` with the decision made by re-planning over known behaviours."""

    route: _Route | None = None
    planner: Lookahead | None = None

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
        last = self.intention
        if last.moving and last.behaviour in executable:
            return self._decision(last.behaviour, executable)
        signature = self.knowledge()
        route = self.route
        if (
            route is not None
            and route.signature == signature
            and route.done < len(route.steps)
            and route.expected() == state.keys
            and route.steps[route.done] in executable
        ):
            route.done += 1
            return self._decision(route.steps[route.done - 1], executable)
        self.route = None
        if self.planner is None:
            self.planner = Lookahead(1.0)
        model = self.model(behaviours)
        order = {name: i for i, name in enumerate(self.manager.goals)}
        self.plans = []
        for goal in sorted(goals, key=lambda g: (-g.motivation, order.get(g.name, 0))):
            plan = self.planner.plan(model, state.keys, goal.condition, signature)
            self.plans.append(GoalPlan(goal.name, plan))
            if plan is None or not plan.steps:
                continue
            step = plan.steps[0]
            if step.startswith(FIND):
                if explorers:
                    return self._decision(explorers[0], executable)
                continue
            if step in executable:
                states = model.replay(state.keys, plan.steps)
                self.route = _Route(signature, list(plan.steps), states, done=1)
                return self._decision(step, executable)
        return self._decision(explorers[0] if explorers else None, executable)

    def _traps(
        self, behaviours: list[Behaviour], goals: list[Goal], state: WorldState
    ) -> list[Veto]:
        """No dead-end guard: the plans see delete lists and the one hand already."""
        return []

    def _decision(self, selected: str | None, executable: frozenset[str]) -> Decision:
        return Decision(
            selected=selected,
            energies={},
            links=(),
            executable=executable,
            threshold=0.0,
            iterations=0,
        )
