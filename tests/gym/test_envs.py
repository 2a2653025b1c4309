"""Gymnasium environments (`app.gym`): checked, seeded, masked, and driving the real agent."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import app.gym
from app.agent.agent import Agent
from app.gym.grid_env import PUT_DOWN, Primitive
from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec

ENVS = [app.gym.GRID_WORLD, app.gym.BEHAVIOUR_SELECTION]

BALL_MAP = """
2 2 2 2 2
2 9 1 4 2
2 2 2 2 2
"""
BALL: dict[str, Any] = {
    "name": "ball",
    "description": "a corridor: the robot, a free cell, a ball with a tag",
    "goals": [{"name": "Explore", "condition": "Explored", "motivation": 0.3}],
    "behaviours": [
        {
            "name": "Move to Unexplored",
            "preconditions": ["Unexplored"],
            "add": ["Explored"],
            "delete": ["Unexplored"],
            "action": {"type": "explore"},
        }
    ],
    "ticks": 20,
    "world": {
        "map": BALL_MAP,
        "placement": "map",
        "objective": ["Play"],
        "objects": [
            {
                "id": "ball",
                "name": "Ball",
                "marker": "4",
                "tag": {
                    "id": "ball",
                    "name": "Ball",
                    "goals": [{"name": "Play", "condition": "Ball Thrown", "motivation": 1}],
                    "behaviours": [
                        {
                            "name": "Pick up Ball",
                            "preconditions": ["Near Ball", "Hand Empty"],
                            "add": ["Have Ball"],
                            "action": {"type": "pick_up", "target": "Ball"},
                        },
                        {
                            "name": "Throw Ball",
                            "preconditions": ["Have Ball"],
                            "add": ["Ball Thrown"],
                            "action": {"type": "use", "target": "Ball"},
                        },
                    ],
                },
            }
        ],
    },
}


def masked_random_episode(env: gym.Env[Any, Any], seed: int, steps: int) -> list[Any]:
    """(action, position, reward, flags) of an episode of masked random actions."""
    rng = np.random.default_rng(seed)
    _obs, info = env.reset(seed=seed)
    trace = []
    for _ in range(steps):
        action = int(rng.choice(np.flatnonzero(info["action_mask"])))
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((action, tuple(obs["position"]), reward, terminated, truncated))
        if terminated or truncated:
            break
    return trace


@pytest.mark.parametrize("env_id", ENVS)
def test_env_when_checked_by_gymnasium_then_passes(env_id: str) -> None:
    env = gym.make(env_id, scenario="dbn-cake")

    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENVS)
def test_env_when_same_seed_then_same_episode_and_other_seed_other_placement(
    env_id: str,
) -> None:
    env = gym.make(env_id, scenario="dbn-cake", max_ticks=120)

    first = masked_random_episode(env, 7, 120)
    again = masked_random_episode(env, 7, 120)
    other = masked_random_episode(env, 8, 120)

    assert first == again
    assert len(first) == 120 and first[-1][4] is True  # truncated at max_ticks
    assert other != first


def test_reset_when_no_seed_then_drawn_from_the_seeded_generator() -> None:
    env = gym.make(app.gym.GRID_WORLD, scenario="dbn-cake")
    env.reset(seed=3)
    _obs, second = env.reset()

    again = gym.make(app.gym.GRID_WORLD, scenario="dbn-cake")
    again.reset(seed=3)
    _obs, repeated = again.reset()

    assert second["seed"] == repeated["seed"] != 3


def test_observation_when_reset_then_robot_start_and_only_the_start_known() -> None:
    env = gym.make(app.gym.BEHAVIOUR_SELECTION, scenario="dbn-cake")

    obs, info = env.reset(seed=0)

    base = env.unwrapped
    assert isinstance(base, app.gym.BehaviourSelectionEnv)
    x, y = (int(v) for v in obs["position"])
    assert obs["map"][y, x] == 9
    assert obs["held"] == 0
    true = {base.tables.propositions[i] for i in np.flatnonzero(obs["propositions"])}
    assert true == {"hand empty", "unexplored"}
    assert [base.tables.behaviours[i].name for i in np.flatnonzero(obs["known"])] == [
        "Move to Unexplored"
    ]
    assert info["action_mask"].tolist() == [1] + [0] * (base.action_space.n - 1)


def test_selection_when_policy_picks_the_networks_choices_then_the_same_run() -> None:
    """Feeding the network's own selections reproduces the network's run tick by tick:
    the hook changes who chooses, nothing else."""
    spec = load_scenario("dbn-cake")
    network = Agent.from_scenario(spec, seed=0)
    env = gym.make(app.gym.BEHAVIOUR_SELECTION, scenario=spec)
    base = env.unwrapped
    assert isinstance(base, app.gym.BehaviourSelectionEnv)
    _obs, info = env.reset(seed=0)
    names = [b.name for b in base.tables.behaviours]
    terminated = False
    total = 0.0
    while not terminated and network.tick_count < 600:
        chosen = network.tick().selected
        action = base.wait_action if chosen is None else names.index(chosen)
        assert info["action_mask"][action] == 1
        obs, reward, terminated, _truncated, info = env.step(action)
        total += reward
        assert tuple(obs["position"]) == network.sim.state().robot
    assert terminated and network.objective_completed()
    assert info["tick"] == network.tick_count
    assert total == pytest.approx(1.0 - 0.01 * network.tick_count)


def test_selection_when_action_masked_out_then_robot_waits_and_says_why() -> None:
    env = gym.make(app.gym.BEHAVIOUR_SELECTION, scenario="dbn-cake")
    base = env.unwrapped
    assert isinstance(base, app.gym.BehaviourSelectionEnv)
    obs, _info = env.reset(seed=0)
    bake = [b.name for b in base.tables.behaviours].index("Bake")

    after, reward, *_rest, info = env.step(bake)

    assert tuple(after["position"]) == tuple(obs["position"])
    assert info["selected"] is None
    assert "'Bake' is not in the network" in info["message"]
    assert reward == pytest.approx(-0.01)


def test_grid_when_walk_pick_up_use_then_goal_reward_and_terminated() -> None:
    spec = ScenarioSpec.model_validate(BALL)
    env = gym.make(app.gym.GRID_WORLD, scenario=spec)

    obs, info = env.reset(seed=0)
    assert info["action_mask"].tolist() == [0, 1, 0, 0, 0, 0, 0]  # walls around, ball unseen
    obs, r1, term1, _t, info = env.step(Primitive.EAST)
    assert tuple(obs["position"]) == (2, 1)
    assert info["action_mask"].tolist() == [0, 0, 0, 1, 1, 0, 0]  # ball blocks the east
    obs, r2, term2, _t, info = env.step(Primitive.PICK_UP)
    assert info["selected"] == "Pick up Ball"
    assert obs["held"] == 1
    assert info["action_mask"][Primitive.USE] == 1
    obs, r3, term3, _t, info = env.step(Primitive.USE)

    assert info["selected"] == "Throw Ball"
    assert (r1, r2) == (pytest.approx(-0.01), pytest.approx(-0.01))
    assert r3 == pytest.approx(0.99)
    assert (term1, term2, term3) == (False, False, True)


def test_grid_when_move_masked_out_then_robot_stays() -> None:
    env = gym.make(app.gym.GRID_WORLD, scenario=ScenarioSpec.model_validate(BALL))
    env.reset(seed=0)

    obs, *_rest, info = env.step(Primitive.WEST)

    assert tuple(obs["position"]) == (1, 1)
    assert info["tick"] == 1


@pytest.mark.skipif(PUT_DOWN is not None, reason="the simulator has a put-down action")
def test_grid_put_down_when_the_simulator_has_none_then_always_masked_out() -> None:
    env = gym.make(app.gym.GRID_WORLD, scenario="dbn-cake", max_ticks=60)
    trace_masks = []
    _obs, info = env.reset(seed=1)
    for _ in range(60):
        trace_masks.append(info["action_mask"][Primitive.PUT_DOWN])
        action = int(np.flatnonzero(info["action_mask"])[0])
        *_rest, info = env.step(action)
    assert set(trace_masks) == {0}


def test_env_when_scenario_is_closed_world_then_error() -> None:
    with pytest.raises(ValueError, match="not a grid scenario"):
        gym.make(app.gym.GRID_WORLD, scenario="bake-cake")
