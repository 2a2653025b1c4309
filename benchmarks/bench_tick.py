"""Where an agent tick's time goes: `dbn run SCENARIO --seed N`'s tick loop, split.

Run from the project root:

    .venv/bin/python -m benchmarks.bench_tick [--scenario dbn-cake] [--seed 0] [--repeats 3]

Runs the scenario's ticks (as `dbn run` does, without the optimal-plan search that
follows them) `--repeats` times under a profiler and prints the median milliseconds
per tick and the share of the tick spent in each part: the engine's decision
(`BehaviourNetwork.decide`), the simulator's step (moving, picking up, using), the
sensing (`World.state`, the robot's memory map and its frontier search), the world
state of the environment manager, reading tags, and the rest of `Agent.tick`
(bookkeeping). Parts are cumulative times of the named functions, so a part called
from inside another is counted in both only where noted.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from collections.abc import Sequence

from app.agent.agent import Agent
from app.scenarios.loader import load_scenario

PARTS = {
    "engine decision": ("app/engine/network.py", "decide"),
    "sim step (act)": ("app/sim/world.py", "step"),
    "sensing (World.state)": ("app/sim/world.py", "state"),
    "environment world state": ("app/agent/environment.py", "world_state"),
    "network build (manager)": ("app/agent/network_manager.py", "network_behaviours"),
    "tags read": ("app/agent/agent.py", "_read_tags"),
}


def run_ticks(scenario: str, seed: int) -> tuple[int, float, pstats.Stats]:
    """Ticks run, seconds of the tick loop, and its profile."""
    spec = load_scenario(scenario)
    agent = Agent.from_scenario(spec, seed=seed)
    profile = cProfile.Profile()
    start = time.perf_counter()
    profile.enable()
    for _ in range(spec.ticks):
        agent.tick()
        if agent.all_goals_completed():
            break
    profile.disable()
    return agent.tick_count, time.perf_counter() - start, pstats.Stats(profile)


def cumulative(stats: pstats.Stats, path: str, name: str) -> float:
    total = 0.0
    for (filename, _line, function), row in stats.stats.items():  # type: ignore[attr-defined]
        if function == name and filename.endswith(path):
            total += row[3]
    return total


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="dbn-cake")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    per_tick: list[float] = []
    shares: dict[str, list[float]] = {part: [] for part in PARTS}
    ticks = 0
    for _ in range(args.repeats):
        ticks, _seconds, stats = run_ticks(args.scenario, args.seed)
        tick_total = cumulative(stats, "app/agent/agent.py", "tick")
        per_tick.append(tick_total / ticks)
        for part, (path, name) in PARTS.items():
            shares[part].append(cumulative(stats, path, name) / tick_total)
    print(
        f"{args.scenario} seed {args.seed}: {ticks} ticks; median of {args.repeats} runs "
        f"under cProfile: {statistics.median(per_tick) * 1e3:.2f} ms per tick"
    )
    for part, values in shares.items():
        print(f"  {part:<28}{statistics.median(values) * 100:6.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
