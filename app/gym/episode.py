"""What both environments share: the scenario's fixed tables, the observation, the reward.

An episode is one run of the agent (`app.agent.agent.Agent`) on a grid scenario with one
seed (the object placement and the engine's random choices). The policy outside decides
what happens in each tick; the agent still senses, reads tags, learns goals and
behaviours, applies add and delete lists and completes goals, so the propositional world
is the one the behaviour network sees.

**Fixed tables** (sizes known before the episode starts, as gymnasium's spaces need):
the *behaviour slots* are the scenario's own behaviours followed by every behaviour on
its objects' tags that the wireless tag manager accepts, in the scenario's order; the
*proposition vocabulary* is every proposition those behaviours, the goals and the tags
name, plus the sensed ones (`app.sim.perception`), in first-seen order, by normalised key.

**Observation** (`gymnasium.spaces.Dict`):

- ``map``, ``Box(0, 9, (height, width), int8)``: the robot's memory map in the legend of
  tables 4-15/5-1 (0 unexplored, 1 floor, 2 wall, 3–8 objects, 9 the robot);
- ``position``, ``Box(0, max(width, height) - 1, (2,), int64)``: the robot's cell (x, y);
- ``held``, ``Discrete(objects + 1)``: 0 an empty hand, i the scenario's i-th object;
- ``propositions``, ``MultiBinary(vocabulary)``: 1 where the proposition is true in the
  decision state;
- ``known``, ``MultiBinary(slots)``: 1 where the slot's behaviour is in the robot's network.

It is the state the next decision is made in (after the next tick's tag reading,
`Agent.prepare`), so ``info["action_mask"]`` fits it.

**Reward**: +1 for each goal of the objective (the world's `objective`, else every goal
not about exploring) completed in the step, minus `step_cost` (0.01) every step.
**Terminated** when the whole objective is completed; **truncated** after `max_ticks`
(default: the scenario's `ticks`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from app.agent.agent import Agent, TickResult
from app.agent.tags import WirelessTagManager
from app.agent.world_spec import WorldSpec
from app.engine.model import Behaviour, WorldState, normalise
from app.engine.vocabulary import GoalStatus
from app.scenarios.build import behaviour_from_spec
from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec
from app.sim.perception import sensed_vocabulary

Observation = dict[str, Any]
Info = dict[str, Any]


@dataclass(frozen=True)
class Tables:
    """The scenario's behaviour slots and proposition vocabulary (module docstring)."""

    behaviours: tuple[Behaviour, ...]
    propositions: tuple[str, ...]
    """Normalised keys."""
    objects: tuple[str, ...]
    """Object ids, in the scenario's order (``held`` = index + 1)."""

    @classmethod
    def of(cls, spec: ScenarioSpec) -> Tables:
        world = WorldSpec.model_validate(spec.world)
        tags = WirelessTagManager(world.max_tag_bytes)
        behaviours = [behaviour_from_spec(b) for b in spec.behaviours]
        named = [*spec.state, *(g.condition or g.name for g in spec.goals)]
        for obj in world.objects:
            tag, _reason = tags.parse(obj.id, obj.tag) if obj.tag is not None else (None, "")
            if tag is None:
                continue
            behaviours += [b.to_behaviour() for b in tag.behaviours]
            named += [g.condition or g.name for g in tag.goals]
            named += tag.propositions
        slots: dict[str, Behaviour] = {}
        for b in behaviours:
            slots.setdefault(b.name, b)
        for b in slots.values():
            named += [*b.precondition_names, *b.add, *b.delete]
        named += sensed_vocabulary(o.name for o in world.objects)
        vocabulary = dict.fromkeys(normalise(p) for p in named)
        return cls(tuple(slots.values()), tuple(vocabulary), tuple(o.id for o in world.objects))


class DbnEnv(gym.Env[Observation, np.int64]):
    """The base of `GridWorldEnv` and `BehaviourSelectionEnv`: episode, observation, reward.

    Subclasses set `action_space`, implement `_mask()` and `_act(action) -> TickResult`.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: str | ScenarioSpec = "dbn-cake",
        *,
        overrides: tuple[str, ...] | list[str] = (),
        max_ticks: int | None = None,
        step_cost: float = 0.01,
    ) -> None:
        spec = (
            scenario if isinstance(scenario, ScenarioSpec) else load_scenario(scenario, overrides)
        )
        if spec.world is None:
            raise ValueError(f"scenario {spec.name!r} has no world: it is not a grid scenario")
        self.scenario = spec
        self.tables = Tables.of(spec)
        self.max_ticks = spec.ticks if max_ticks is None else max_ticks
        if self.max_ticks < 1:
            raise ValueError("max_ticks must be at least 1")
        self.step_cost = float(step_cost)
        self._index = {key: i for i, key in enumerate(self.tables.propositions)}
        self._slot = {b.name: i for i, b in enumerate(self.tables.behaviours)}
        probe = Agent.from_scenario(spec, seed=0)
        width, height = probe.sim.grid.width, probe.sim.grid.height
        self.observation_space = gym.spaces.Dict(
            {
                "map": gym.spaces.Box(0, 9, (height, width), np.int8),
                "position": gym.spaces.Box(0, max(width, height) - 1, (2,), np.int64),
                "held": gym.spaces.Discrete(len(self.tables.objects) + 1),
                "propositions": gym.spaces.MultiBinary(len(self.tables.propositions)),
                "known": gym.spaces.MultiBinary(len(self.tables.behaviours)),
            }
        )
        self.agent = probe
        self.episode_seed = 0
        self.state: WorldState = probe.prepare()
        self._completed = 0

    # --- gymnasium interface -----------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, Info]:
        """A new episode: `seed` fixes the object placement and the engine's random
        choices (without one, a seed is drawn from the environment's generator)."""
        super().reset(seed=seed)
        self.episode_seed = (
            int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        )
        self.agent = Agent.from_scenario(self.scenario, seed=self.episode_seed)
        self.state = self.agent.prepare()
        self._completed = self._objective_done()
        return self._observation(), self._info(None)

    def step(self, action: np.int64 | int) -> tuple[Observation, float, bool, bool, Info]:
        if not self.action_space.contains(np.int64(action)):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        result = self._act(int(action))
        self.state = self.agent.prepare()
        done = self._objective_done()
        reward = float(done - self._completed) - self.step_cost
        self._completed = done
        terminated = self.agent.objective_completed()
        truncated = not terminated and self.ticks >= self.max_ticks
        return self._observation(), reward, terminated, truncated, self._info(result)

    # --- for subclasses ----------------------------------------------------------------

    def _mask(self) -> NDArray[np.int8]:
        raise NotImplementedError

    def _act(self, action: int) -> TickResult:
        raise NotImplementedError

    @property
    def ticks(self) -> int:
        """Ticks played in this episode (the next one is prepared, not yet played)."""
        return self.agent.tick_count - 1

    def executable(self) -> list[Behaviour]:
        """The network's behaviours executable in the decision state, in network order."""
        return [b for b in self.agent.manager.network_behaviours() if b.is_executable(self.state)]

    # --- observation, info, reward -----------------------------------------------------

    def _observation(self) -> Observation:
        sim = self.agent.sim
        markers = sim.markers()
        rows = sim.memory.rows(markers, sim.state().robot)
        grid = np.array(
            [[int(c) if c.isdigit() else 3 for c in row] for row in rows], dtype=np.int8
        )
        propositions = np.zeros(len(self.tables.propositions), dtype=np.int8)
        for key in self.state.keys:
            index = self._index.get(key)
            if index is not None:
                propositions[index] = 1
        known = np.zeros(len(self.tables.behaviours), dtype=np.int8)
        for b in self.agent.manager.network_behaviours():
            slot = self._slot.get(b.name)
            if slot is not None:
                known[slot] = 1
        hand = sim.state().hand
        held = 0 if hand is None else self.tables.objects.index(hand) + 1
        return {
            "map": grid,
            "position": np.array(sim.state().robot, dtype=np.int64),
            "held": held,
            "propositions": propositions,
            "known": known,
        }

    def _info(self, result: TickResult | None) -> Info:
        info: Info = {
            "action_mask": self._mask(),
            "tick": self.ticks,
            "seed": self.episode_seed,
            "objective_completed": self.agent.objective_completed(),
        }
        if result is not None:
            info.update(
                selected=result.selected, action_ok=result.action_ok, message=result.message
            )
        return info

    def _objective_done(self) -> int:
        goals = self.agent.manager.goals
        return sum(
            1
            for name in self.agent.objective()
            if name in goals and goals[name].status is GoalStatus.COMPLETED
        )
