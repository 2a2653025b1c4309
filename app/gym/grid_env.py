"""`dbn/GridWorld-v0`: the grid world with primitive actions.

- 0 north, 1 east, 2 south, 3 west: one cell (y grows southwards), onto floor free of
  objects;
- 4 pick up: the first executable learned behaviour whose action is ``pick_up``;
- 5 put down: the first executable learned behaviour whose action is ``put_down``
  (always masked out while the simulator has no put-down action type);
- 6 use: the first executable learned behaviour whose action is ``use`` or that has no
  simulator action (Heat Oven, Mix, Bake: its add and delete lists only).

The hand actions are the robot's learned skills: the propositional world (``Have
Sugar``, ``Oven On``, the goals) changes only through behaviours' add and delete lists,
so a hand action runs the behaviour that does it, in the order the robot learned them
("first executable"). Walking replaces ``explore`` and ``go_to``. A move sets the robot
on the neighbouring cell and the tick senses there (the simulator has no one-cell move
action, so the environment places the robot; the cell is one the robot could step onto).
``info["action_mask"]`` marks the allowed actions; a masked-out action makes the robot
wait for the tick.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from app.agent.agent import Choice, TickResult
from app.engine.model import Behaviour
from app.gym.episode import DbnEnv
from app.sim.grid import STEPS, Cell
from app.sim.world import ActionType


class Primitive(IntEnum):
    NORTH = 0
    EAST = 1
    SOUTH = 2
    WEST = 3
    PICK_UP = 4
    PUT_DOWN = 5
    USE = 6


PUT_DOWN: str | None = next((t.value for t in ActionType if t.value == "put_down"), None)
"""The simulator's put-down action type, where it has one."""

HAND: dict[Primitive, frozenset[str | None]] = {
    Primitive.PICK_UP: frozenset({ActionType.PICK_UP.value}),
    Primitive.PUT_DOWN: frozenset({PUT_DOWN}) if PUT_DOWN is not None else frozenset(),
    Primitive.USE: frozenset({ActionType.USE.value, ActionType.WAIT.value, None}),
}
"""Which behaviours' action types each hand action runs (None: no simulator action)."""


def action_type(behaviour: Behaviour) -> str | None:
    action = behaviour.action
    if action is None:
        return None
    kind = action.get("type")
    return None if kind is None else str(kind)


class GridWorldEnv(DbnEnv):
    """Primitive control of the robot (module docstring)."""

    def __init__(self, scenario: Any = "dbn-cake", **kwargs: Any) -> None:
        super().__init__(scenario, **kwargs)
        self.action_space = gym.spaces.Discrete(len(Primitive))

    def _target(self, direction: int) -> Cell | None:
        """The neighbouring cell in `direction` if the robot can step onto it."""
        sim = self.agent.sim
        dx, dy = STEPS[direction]
        x, y = sim.robot
        cell = (x + dx, y + dy)
        if not sim.grid.in_bounds(cell) or sim.grid.is_wall(cell):
            return None
        if any(o.cell == cell for o in sim.state().objects):
            return None
        return cell

    def _hand(self, primitive: Primitive) -> Behaviour | None:
        kinds = HAND[primitive]
        return next((b for b in self.executable() if action_type(b) in kinds), None)

    def _mask(self) -> NDArray[np.int8]:
        mask = np.zeros(len(Primitive), dtype=np.int8)
        for p in Primitive:
            if p <= Primitive.WEST:
                mask[p] = self._target(p) is not None
            else:
                mask[p] = self._hand(p) is not None
        return mask

    def _act(self, action: int) -> TickResult:
        primitive = Primitive(action)
        if primitive <= Primitive.WEST:
            cell = self._target(primitive)
            if cell is not None:
                self.agent.sim.robot = cell
            return self.agent.tick(Choice(None))
        behaviour = self._hand(primitive)
        return self.agent.tick(Choice(behaviour.name if behaviour is not None else None))
