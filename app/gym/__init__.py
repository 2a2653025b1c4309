"""Gymnasium environments of the grid world (extra ``gym``: gymnasium, numpy).

``import app.gym`` registers

- ``dbn/GridWorld-v0`` (`app.gym.grid_env`): primitive actions (moves, pick up, put down,
  use) with ``info["action_mask"]``;
- ``dbn/BehaviourSelection-v0`` (`app.gym.selection_env`): an action picks one of the
  known behaviours, masked to the executable ones, so a learned policy replaces
  spreading activation.

Both take ``scenario`` (a built-in name or a path, default ``dbn-cake``), ``overrides``
(``--set`` style ``KEY=VALUE`` strings), ``max_ticks`` and ``step_cost``:
``gymnasium.make("dbn/BehaviourSelection-v0", scenario="dbn-multigoal")``. Observation,
reward and seeding: `app.gym.episode`.
"""

from __future__ import annotations

import gymnasium

from app.gym.grid_env import GridWorldEnv
from app.gym.selection_env import BehaviourSelectionEnv

GRID_WORLD = "dbn/GridWorld-v0"
BEHAVIOUR_SELECTION = "dbn/BehaviourSelection-v0"

for _id, _entry in (
    (GRID_WORLD, "app.gym.grid_env:GridWorldEnv"),
    (BEHAVIOUR_SELECTION, "app.gym.selection_env:BehaviourSelectionEnv"),
):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)

__all__ = ["BEHAVIOUR_SELECTION", "GRID_WORLD", "BehaviourSelectionEnv", "GridWorldEnv"]
