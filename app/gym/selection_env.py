"""`dbn/BehaviourSelection-v0`: a policy picks the behaviour, instead of spreading activation.

Action ``i < slots``: run the behaviour in slot i (`app.gym.episode.Tables`); action
``slots``: wait. ``info["action_mask"]`` marks the slots whose behaviour is in the
robot's network and executable in the decision state; waiting is allowed only when no
behaviour is. Each step is one tick of the agent with the chosen behaviour
(`Agent.tick(Choice(name))`): it senses, reads tags, learns, acts, applies the add and
delete lists and completes goals as always, and spreads no energy. A masked-out action
makes the robot wait for the tick (`info["message"]` says why).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from app.agent.agent import Choice, TickResult
from app.gym.episode import DbnEnv


class BehaviourSelectionEnv(DbnEnv):
    """Behaviour selection as a discrete, masked action (module docstring)."""

    def __init__(self, scenario: Any = "dbn-cake", **kwargs: Any) -> None:
        super().__init__(scenario, **kwargs)
        self.action_space = gym.spaces.Discrete(len(self.tables.behaviours) + 1)
        self.wait_action = len(self.tables.behaviours)

    def slot_name(self, action: int) -> str | None:
        """The behaviour an action names (None: wait)."""
        return None if action == self.wait_action else self.tables.behaviours[action].name

    def _mask(self) -> NDArray[np.int8]:
        mask = np.zeros(self.wait_action + 1, dtype=np.int8)
        for b in self.executable():
            slot = self._slot.get(b.name)
            if slot is not None:
                mask[slot] = 1
        if not mask.any():
            mask[self.wait_action] = 1
        return mask

    def _act(self, action: int) -> TickResult:
        return self.agent.tick(Choice(self.slot_name(action)))
