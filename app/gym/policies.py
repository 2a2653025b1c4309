"""Policies to compare with the behaviour network on the same seeds
(`examples/compare_policies.py`).

- `RandomPolicy`: uniform over the actions ``info["action_mask"]`` allows (a generator
  seeded by the policy's and the episode's seed);
- `RelaxedPlanPolicy`: a planner's greedy heuristic instead of spreading activation
  (the FF heuristic of classical planning). For each allowed behaviour b it takes the
  relaxed state after b, S' = S ∪ add b (delete lists ignored), and the size of a
  relaxed plan for each goal from there: best supporters by h_add, c(p) = 0 for
  p ∈ S', else min over behaviours adding p of 1 + Σ_{q ∈ pre} c(q), the plan read
  backwards from the goal; a proposition no known behaviour adds (found only by
  exploring) counts `unknown` (10). h(S') = Σ_g m_g · |plan_g|, m_g the goal's
  motivation. It picks the smallest h(S'), ties to behaviours that do not move the robot
  (act where it stands before leaving), then to the learned order; like the network it
  needs commitment: a ``go_to`` or ``explore`` picked last is kept until its add list is
  true (``Explored``: the whole reachable map; kept only until the state changes, it
  completed 1 of seeds 0–4; without commitment it oscillates between two go-tos as the
  thesis' network does, figure 5-5);
- the network itself: `network_episode` runs the agent's own selection (spreading
  activation) for the same seed and tick limit.

`play` runs one episode; `summary` reports success (objective completed within the tick
limit) and the median ticks of the successful episodes, the measures of `dbn sweep`.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from app.agent.agent import Agent
from app.engine.model import Behaviour
from app.gym.episode import DbnEnv, Info, Observation
from app.scenarios.schema import ScenarioSpec


class Policy(Protocol):
    def begin(self, seed: int) -> None:
        """A new episode with this seed starts."""

    def act(self, obs: Observation, info: Info) -> int: ...


def allowed(info: Info) -> NDArray[np.intp]:
    return np.flatnonzero(info["action_mask"])


@dataclass
class RandomPolicy:
    """Uniform over the allowed actions."""

    seed: int = 0
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def begin(self, seed: int) -> None:
        self.rng = np.random.default_rng([self.seed, seed])

    def act(self, obs: Observation, info: Info) -> int:
        return int(self.rng.choice(allowed(info)))


@dataclass
class RelaxedPlanPolicy:
    """Greedy one-step look-ahead on the relaxed-plan size (module docstring), for
    `dbn/BehaviourSelection-v0`; it reads the agent's goals and behaviours from `env`."""

    env: Any
    unknown: float = 10.0
    last: int | None = None

    def begin(self, seed: int) -> None:
        self.last = None

    def cost(self, true: frozenset[str], goals: list[tuple[str, float]]) -> float:
        """Σ_g m_g · (behaviours in g's relaxed plan + `unknown` per proposition no known
        behaviour adds), the plan extracted backwards along h_add's best supporters."""
        behaviours = self.env.agent.manager.network_behaviours()
        made = frozenset().union(*(b.add_keys for b in behaviours))
        cost: dict[str, float] = dict.fromkeys(true, 0.0)
        supporter: dict[str, Behaviour] = {}

        def of(p: str) -> float:
            return cost.get(p, math.inf if p in made else self.unknown)

        changed = True
        while changed:
            changed = False
            for b in behaviours:
                c = 1.0 + sum(min(of(q) for q in entry) for entry in b.pre_entries)
                for p in b.add_keys:
                    if c < of(p):
                        cost[p], supporter[p] = c, b
                        changed = True
        total = 0.0
        for goal, motivation in goals:
            plan: set[str] = set()
            missing: set[str] = set()
            todo, seen = [goal], set()
            while todo:
                p = todo.pop()
                if p in seen or p in true:
                    continue
                seen.add(p)
                b = supporter.get(p)
                if b is None:
                    missing.add(p)
                elif b.name not in plan:
                    plan.add(b.name)
                    todo.extend(min(entry, key=of) for entry in b.pre_entries)
            total += motivation * (len(plan) + self.unknown * len(missing))
        return total

    def act(self, obs: Observation, info: Info) -> int:
        choices = [int(a) for a in allowed(info)]
        slots = self.env.tables.behaviours
        state = self.env.state
        last = self.last
        if last is not None and last in choices and last < len(slots):
            b = slots[last]
            if _moves(b) and not b.add_keys <= state.keys:
                return last
        goals = [(g.key, g.motivation) for g in self.env.agent.manager.network_goals(state)]

        def score(action: int) -> tuple[float, int, int]:
            if action >= len(slots):
                return (math.inf, 1, action)
            b = slots[action]
            return (self.cost(state.keys | b.add_keys, goals), int(_moves(b)), action)

        self.last = min(choices, key=score)
        return self.last


def _moves(behaviour: Behaviour) -> bool:
    action = behaviour.action
    return action is not None and action.get("type") in ("go_to", "explore")


@dataclass(frozen=True)
class Episode:
    seed: int
    success: bool
    ticks: int


def play(env: DbnEnv, policy: Policy, seed: int) -> Episode:
    """One episode of `policy` in `env` with `seed`."""
    policy.begin(seed)
    obs, info = env.reset(seed=seed)
    while True:
        obs, _reward, terminated, truncated, info = env.step(policy.act(obs, info))
        if terminated or truncated:
            return Episode(seed, bool(terminated), int(info["tick"]))


def network_episode(spec: ScenarioSpec, seed: int, max_ticks: int) -> Episode:
    """The behaviour network's own run with the same seed and tick limit."""
    agent = Agent.from_scenario(spec, seed=seed)
    while agent.tick_count < max_ticks and not agent.objective_completed():
        agent.tick()
    return Episode(seed, agent.objective_completed(), agent.tick_count)


def summary(episodes: list[Episode]) -> dict[str, Any]:
    """Success rate and median ticks of the successful episodes (None if none)."""
    wins = [e.ticks for e in episodes if e.success]
    return {
        "runs": len(episodes),
        "successes": len(wins),
        "success_rate": len(wins) / len(episodes) if episodes else 0.0,
        "ticks_median": statistics.median(wins) if wins else None,
    }
