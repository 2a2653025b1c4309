"""Where an agent tick's time goes: `dbn run SCENARIO --seed N`'s tick loop, split.

Run from the project root:

    .venv/bin/python -m benchmarks.bench_tick [--scenario dbn-cake] [--seed 0] [--repeats 3]
        [--caches]

Runs the scenario's ticks (as `dbn run` does, without the optimal-plan search that
follows them) `--repeats` times under a profiler and prints the median milliseconds
per tick and the share of the tick spent in each part: the engine's decision
(`BehaviourNetwork.decide`), the simulator's step (moving, picking up, using), the
sensing (`World.state`, the robot's memory map and its frontier search), the world
state of the environment manager, reading tags, and the rest of `Agent.tick`
(bookkeeping). Parts are cumulative times of the named functions, so a part called
from inside another is counted in both (`World.state` is also called by the step).

With ``--caches`` it instead times the tick loop's CPU time without the profiler, switching the two
tick caches on and off in one process (interleaved runs, minimum per variant): the O(1)
frontier test of `RobotMemory.is_frontier` against the window scan it replaced, and the
reused transfer plan (`spreading.transfer._SHARED_PLANS`) against none.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from collections.abc import Sequence

from app.agent.agent import Agent
from app.engine.spreading import transfer
from app.scenarios.loader import load_scenario
from app.sim import robot
from app.sim.grid import Cell, Legend

PARTS = {
    "engine decision": ("app/engine/network.py", "decide"),
    "sim step (act)": ("app/sim/world.py", "step"),
    "sensing (World.state)": ("app/sim/world.py", "state"),
    "environment world state": ("app/agent/environment.py", "world_state"),
    "network build (manager)": ("app/agent/network_manager.py", "network_behaviours"),
    "tags read": ("app/agent/agent.py", "_read_tags"),
    "progress tracker (goal views, symbolic model)": ("app/agent/agent.py", "goal_views"),
    "breadth-first searches (grid.bfs_path)": ("app/sim/grid.py", "bfs_path"),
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


def _scanned_frontier(memory: robot.RobotMemory, cell: Cell) -> bool:
    """The frontier test before the prefix sums: scan the sensing window."""
    r = memory.sense_radius
    x0, y0 = cell
    for y in range(max(0, y0 - r), min(memory.height, y0 + r + 1)):
        row = memory.terrain[y]
        for x in range(max(0, x0 - r), min(memory.width, x0 + r + 1)):
            if row[x] == Legend.UNEXPLORED:
                return True
    return False


def compare_caches(scenario: str, seed: int, repeats: int) -> None:
    """Milliseconds per tick with each combination of the two caches (module docstring)."""
    prefix = robot.RobotMemory.is_frontier
    size = transfer._SHARED_SIZE
    variants = {
        "neither cache": (_scanned_frontier, 0),
        "O(1) frontier test": (prefix, 0),
        "reused transfer plan": (_scanned_frontier, size),
        "both": (prefix, size),
    }
    times: dict[str, list[float]] = {name: [] for name in variants}
    spec = load_scenario(scenario)
    try:
        for _ in range(repeats):
            for name, (frontier, kept) in variants.items():
                robot.RobotMemory.is_frontier = frontier  # type: ignore[method-assign,assignment]
                transfer._SHARED_SIZE = kept
                transfer._SHARED_PLANS.clear()
                agent = Agent.from_scenario(spec, seed=seed)
                start = time.process_time()
                for _ in range(spec.ticks):
                    agent.tick()
                    if agent.all_goals_completed():
                        break
                times[name].append((time.process_time() - start) / agent.tick_count)
    finally:
        robot.RobotMemory.is_frontier = prefix  # type: ignore[method-assign]
        transfer._SHARED_SIZE = size
    print(
        f"{scenario} seed {seed}: CPU ms per tick (process time), minimum of {repeats} "
        "interleaved runs"
    )
    for name, values in times.items():
        print(f"  {name:<24}{min(values) * 1e3:8.3f}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="dbn-cake")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--caches", action="store_true", help="time the tick caches on/off")
    args = parser.parse_args(argv)
    if args.caches:
        compare_caches(args.scenario, args.seed, args.repeats)
        return 0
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
