"""Compare selection mechanisms on the same seeds: the behaviour network (spreading
activation) against policies driving the Gymnasium environments of `app.gym`.

    .venv/bin/python examples/compare_policies.py --scenario dbn-cake --seeds 20

Policies (`app.gym.policies`): ``network`` (the agent's own selection), ``random`` and
``relaxed-plan`` on ``dbn/BehaviourSelection-v0`` (pick one executable behaviour per
tick), ``random-primitive`` on ``dbn/GridWorld-v0`` (moves and hand actions). Each runs
seeds 0 … N−1 (the object placements of ``dbn sweep --seeds N``) with the scenario's
tick limit and prints the success rate and the median ticks of the successful runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym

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

POLICIES = ("network", "random", "relaxed-plan", "random-primitive")


def compare(
    scenario: str, seeds: Sequence[int], ticks: int | None, policies: Sequence[str] = POLICIES
) -> dict[str, dict[str, Any]]:
    """`summary` of each policy over the same seeds."""
    spec = load_scenario(scenario)
    limit = spec.ticks if ticks is None else ticks
    selection = gym.make(app.gym.BEHAVIOUR_SELECTION, scenario=spec, max_ticks=limit).unwrapped
    primitive = gym.make(app.gym.GRID_WORLD, scenario=spec, max_ticks=limit).unwrapped
    runners: dict[str, Callable[[int], Episode]] = {
        "network": lambda seed: network_episode(spec, seed, limit),
        "random": lambda seed: play(selection, RandomPolicy(), seed),
        "relaxed-plan": lambda seed: play(selection, RelaxedPlanPolicy(selection), seed),
        "random-primitive": lambda seed: play(primitive, RandomPolicy(), seed),
    }
    return {name: summary([runners[name](seed) for seed in seeds]) for name in policies}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="dbn-cake")
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0 … N−1 (default 20)")
    parser.add_argument("--ticks", type=int, default=None, help="tick limit (scenario's)")
    parser.add_argument("--policies", default=",".join(POLICIES), help="comma-separated")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.policies.split(",") if n.strip()]
    unknown = sorted(set(names) - set(POLICIES))
    if unknown or args.seeds < 1:
        parser.error(f"unknown policies {unknown}" if unknown else "--seeds must be ≥ 1")
    results = compare(args.scenario, range(args.seeds), args.ticks, names)
    if args.json:
        json.dump(results, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"{args.scenario}, seeds 0 to {args.seeds - 1}")
    print(f"{'policy':<18}{'success':>12}{'median ticks':>14}")
    for name, r in results.items():
        median = "-" if r["ticks_median"] is None else f"{r['ticks_median']:g}"
        print(f"{name:<18}{r['successes']:>5} / {r['runs']:<4}{median:>14}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
