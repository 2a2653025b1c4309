"""The policies of `app.gym.policies` and the comparison example."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import gymnasium as gym
import pytest

import app.gym
from app.gym.policies import (
    Episode,
    RandomPolicy,
    RelaxedPlanPolicy,
    network_episode,
    play,
    summary,
)
from app.scenarios.loader import load_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "compare_policies.py"


def selection_env() -> app.gym.BehaviourSelectionEnv:
    env = gym.make(app.gym.BEHAVIOUR_SELECTION, scenario="dbn-cake").unwrapped
    assert isinstance(env, app.gym.BehaviourSelectionEnv)
    return env


def test_relaxed_plan_when_dbn_cake_seed_3_then_bakes_the_cake() -> None:
    env = selection_env()

    episode = play(env, RelaxedPlanPolicy(env), 3)

    assert episode.success
    assert episode.ticks < env.max_ticks
    assert env.agent.manager.goals["Bake Cake"].status.value == "completed"


def test_random_when_same_seed_then_same_episode() -> None:
    env = selection_env()

    first = play(env, RandomPolicy(), 5)
    again = play(env, RandomPolicy(), 5)

    assert first == again


def test_network_episode_when_seed_0_then_as_the_network_run() -> None:
    spec = load_scenario("dbn-cake")

    episode = network_episode(spec, 0, 600)

    assert episode.success and 0 < episode.ticks < 600
    assert network_episode(spec, 0, 600) == episode


def test_summary_when_some_fail_then_rate_and_median_of_successes() -> None:
    episodes = [Episode(0, True, 10), Episode(1, False, 600), Episode(2, True, 30)]

    assert summary(episodes) == {
        "runs": 3,
        "successes": 2,
        "success_rate": pytest.approx(2 / 3),
        "ticks_median": 20,
    }


def test_example_when_run_on_one_seed_then_json_per_policy(
    capsys: pytest.CaptureFixture[str],
) -> None:
    spec = importlib.util.spec_from_file_location("compare_policies", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    assert module.main(["--seeds", "1", "--policies", "network,relaxed-plan", "--json"]) == 0

    results = json.loads(capsys.readouterr().out)
    assert set(results) == {"network", "relaxed-plan"}
    assert results["network"]["successes"] == 1
