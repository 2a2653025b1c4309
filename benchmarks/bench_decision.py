"""Speed of one decision (build links + spread + select) on seeded random networks.

Run from the project root:

    .venv/bin/python -m benchmarks.bench_decision [--sizes 10,100,1000,10000]
        [--strategies maes,tyrrell,...] [--backends numpy,python] [--repeats 7]
        [--seed 0] [--clock wall|cpu] [--json]

For every size it builds one random propositional network (`random_network`) and, per
repeat, a fresh world state (each proposition true with probability ½, drawn from the
seed), so no decision is timed on a state an earlier one has seen. Every row times
`BehaviourNetwork.decide` from zero activation with ``max_iterations=1``: the active links
of the state, one iteration of spreading and the selection (which may select nothing at
the threshold). The repeats are interleaved — repeat r times every row on state r, in an
order rotated each repeat — and each row reports its median, so a noisy machine slows
every row alike.

The first decision of a network (on a cold start: nothing shared from an earlier network)
also builds what it keeps while its behaviours stay the same (the numpy backend's
`arrays.LinkPool`, the python backend's `links.PropositionIndex`); it is reported apart,
as `first ms`, the median of `COLD_STARTS` cold starts, each on a fresh state of its own
and interleaved across rows (no repeat is timed on those states). A row per Maes-family
strategy and backend (`maes` is the numpy backend, the default; `maes/python` the readable
reference), and the other strategies.

Right after its timed decision each row decides once more, on a second fresh state, and
that decision is timed apart (`b2b`, back to back: the row's code and arrays still in the
caches, as when an engine decides again at once). The interleaved median is the one the
targets read: a decision after other work is what a robot's tick makes (its simulator
ran in between), and on this machine 10 ms of other Python work slow the next
microseconds several-fold (README, "Warm and cold caches").

The numpy backend's compiled loops (`app.engine.kernels`, numba) are readied once before
the first row, as the service does at its start (the time is printed; ``DBN_KERNELS=0``
times the array operations alone).

The "(baseline)" row times one dictionary look-up per active link of the same state and
no engine work at all: the machine's own speed, measured in the same run. Targets are
ratios to it (issue 10): one `maes` decision at most 2× the baseline at 1 000 and 10 000
behaviours, its first decision at most 20×.
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import math
import random
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from app.engine import kernels
from app.engine.arrays import forget_shared_pools
from app.engine.links import build_links, forget_shared_indexes
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.network import BehaviourNetwork, Parameters
from app.engine.spreading import get_spreader
from app.engine.vocabulary import Strategy

PRECONDITIONS = (1, 4)
ADD = (1, 3)
DELETE = (0, 2)
GOALS = 5
TARGET_RATIOS = {("maes", 1000): 2.0, ("maes", 10000): 2.0}
"""Median decision / median baseline, at most (issue 10)."""
FIRST_RATIO = 20.0
"""First decision / median baseline, at most, for the rows of `TARGET_RATIOS`."""
MAES_FAMILY = ("maes", "tyrrell", "goal_division")


@dataclass(frozen=True)
class RandomNetwork:
    """A seeded random propositional network: behaviours, goals and a world state."""

    behaviours: tuple[Behaviour, ...]
    goals: tuple[Goal, ...]
    state: WorldState
    vocabulary: tuple[str, ...]


def random_network(size: int, seed: int, *, goals: int = GOALS) -> RandomNetwork:
    """`size` behaviours over a vocabulary of `size` propositions (at least 8).

    Each behaviour has 1–4 distinct preconditions, 1–3 add propositions (none of them a
    precondition) and 0–2 delete propositions (none of them added), drawn uniformly.
    `goals` goals (at most the vocabulary) want distinct random propositions, with
    motivations in [0.5, 1.5]; each proposition is true in the state with probability ½.
    Everything is drawn from one `random.Random(seed)`.
    """
    if size < 1:
        raise ValueError("size must be at least 1")
    rng = random.Random(seed)
    vocabulary = tuple(f"p{i}" for i in range(max(size, 8)))
    behaviours = []
    for i in range(size):
        pre = rng.sample(vocabulary, rng.randint(*PRECONDITIONS))
        add = _sample_without(rng, vocabulary, rng.randint(*ADD), set(pre))
        delete = _sample_without(rng, vocabulary, rng.randint(*DELETE), set(add))
        behaviours.append(Behaviour(f"b{i}", tuple(pre), tuple(add), tuple(delete)))
    conditions = rng.sample(vocabulary, min(goals, len(vocabulary)))
    goal_list = tuple(
        Goal(f"g{i}", condition, round(rng.uniform(0.5, 1.5), 3))
        for i, condition in enumerate(conditions)
    )
    state = WorldState(p for p in vocabulary if rng.random() < 0.5)
    return RandomNetwork(tuple(behaviours), goal_list, state, vocabulary)


def _sample_without(
    rng: random.Random, vocabulary: Sequence[str], count: int, excluded: set[str]
) -> list[str]:
    """`count` distinct propositions not in `excluded` (rejection sampling, O(count))."""
    chosen: list[str] = []
    while len(chosen) < count:
        candidate = vocabulary[rng.randrange(len(vocabulary))]
        if candidate not in excluded and candidate not in chosen:
            chosen.append(candidate)
    return chosen


def available_strategies() -> list[Strategy]:
    """The strategies whose module exists in this tree."""
    return [s for s in Strategy if importlib.util.find_spec(f"app.engine.spreading.{s.value}")]


def fresh_states(network: RandomNetwork, count: int, seed: int) -> list[WorldState]:
    """`count` world states over the network's vocabulary, each proposition true with
    probability ½, from one `random.Random` seeded by `seed` (not the network's)."""
    rng = random.Random(f"states-{seed}")
    return [WorldState(p for p in network.vocabulary if rng.random() < 0.5) for _ in range(count)]


@dataclass
class Row:
    """One timed row: a strategy and backend (or the baseline) on one network."""

    name: str
    strategy: Strategy | None
    options: dict[str, str]
    engine: BehaviourNetwork | None = None
    first: float | None = None
    firsts: list[float] = field(default_factory=list)
    times: list[float] | None = None
    warm_times: list[float] = field(default_factory=list)
    """Back to back: the decision right after the timed one, on a second fresh state."""
    links: int = 0


def rows_for(strategies: Sequence[Strategy], backends: Sequence[str]) -> list[Row]:
    """A row per strategy, and per backend for the Maes family; the baseline last."""
    rows = []
    for strategy in strategies:
        if strategy.value in MAES_FAMILY:
            for backend in backends:
                name = strategy.value if backend == "numpy" else f"{strategy.value}/{backend}"
                rows.append(Row(name, strategy, {"backend": backend}))
        else:
            rows.append(Row(strategy.value, strategy, {}))
    rows.append(Row(BASELINE, None, {}))
    return rows


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
"""``--clock``: wall time (default), or this process's CPU time, which other jobs on a
shared machine disturb far less (every row, the baseline included, is timed with it)."""
_clock_of = {"clock": time.perf_counter}


def _clock() -> float:
    return _clock_of["clock"]()


COLD_STARTS = 3
"""First decisions timed per row, each a cold start on a fresh state of its own; the row
reports their median (one sample alone is at the mercy of whatever else the machine does
at that moment)."""


def first_decision(network: RandomNetwork, row: Row, state: WorldState) -> None:
    """Time the row's first decision on a cold start (into `Row.firsts`), keep its engine."""
    assert row.strategy is not None
    forget_shared_indexes()
    forget_shared_pools()
    gc.collect()
    start = _clock()
    engine = BehaviourNetwork(
        network.behaviours,
        network.goals,
        strategy=row.strategy,
        params=Parameters(max_iterations=1),
        options=row.options,
        seed=0,
    )
    engine.decide(state)
    row.firsts.append(_clock() - start)
    row.first = statistics.median(row.firsts)
    row.engine = engine
    row.times = []


def time_decision(row: Row, state: WorldState, into: list[float] | None = None) -> None:
    """Time one decision of the row's engine on `state`, from zero activation, into
    `into` (default the row's `times`)."""
    assert row.engine is not None and row.times is not None
    row.engine.activation = {}
    start = _clock()
    row.engine.decide(state)
    (row.times if into is None else into).append(_clock() - start)


BASELINE = "(baseline)"
"""Row name of the reference pass: one dictionary look-up per link, by target name."""


def time_baseline(targets: Sequence[str], energy: dict[str, float]) -> float:
    """Seconds of one dictionary read per active link (`targets`: their target names).

    No engine work: the machine's own speed, against which the strategies are read.
    """
    start = _clock()
    total = 0.0
    for target in targets:
        total += energy.get(target, 0.0)
    return _clock() - start


SPLIT_PARTS = {
    "view (state, executable)": ("app/engine/network.py", "view"),
    "links": ("app/engine/links.py", "build_link_table"),
    "transfer plan": ("app/engine/spreading/transfer.py", "transfer_plan"),
    "maes plan (arrays)": ("app/engine/arrays.py", "_make_plan"),
    "maes plan (python)": ("app/engine/coefficients.py", "make_plan"),
    "iteration": ("app/engine/spreading/", "spread_"),
    "selection": ("app/engine/network.py", "_select"),
    "energies": ("app/engine/network.py", "_energies"),
}
"""Parts of a decision for ``--split``: (file, function name prefix), cumulative time."""


def split(network: RandomNetwork, strategy: Strategy, repeats: int, seed: int) -> dict[str, float]:
    """Share of a decision's time in each of `SPLIT_PARTS`, under cProfile, fresh states.

    The iteration includes the plan it makes on first use (shares overlap there).
    """
    import cProfile
    import pstats

    states = fresh_states(network, repeats + 1, seed)
    engine = BehaviourNetwork(
        network.behaviours,
        network.goals,
        strategy=strategy,
        params=Parameters(max_iterations=1),
    )
    engine.decide(states[0])
    profile = cProfile.Profile()
    for state in states[1:]:
        engine.activation = {}
        profile.enable()
        engine.decide(state)
        profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]

    def cumulative(path: str, prefix: str) -> float:
        return sum(
            float(row[3])
            for (filename, _line, function), row in stats.items()
            if function.startswith(prefix) and path in filename
        )

    total = cumulative("app/engine/network.py", "decide")
    return {part: cumulative(*where) / total for part, where in SPLIT_PARTS.items()}


def growth(t1: float, t2: float, n1: int, n2: int) -> float | None:
    """log(t2/t1) / log(n2/n1), or None when undefined."""
    if t1 <= 0 or t2 <= 0 or n1 <= 0 or n2 <= n1:
        return None
    return math.log(t2 / t1) / math.log(n2 / n1)


def run(
    sizes: Sequence[int],
    strategies: Sequence[Strategy],
    repeats: int,
    seed: int,
    budget: float,
    *,
    backends: Sequence[str] = ("numpy", "python"),
) -> list[dict[str, object]]:
    """One result per (row, size) measured (module docstring).

    A row whose median exceeds `budget` seconds is not run at larger sizes.
    """
    results: list[dict[str, object]] = []
    previous: dict[str, tuple[int, int, float]] = {}
    stopped: set[str] = set()
    for n in sizes:
        network = random_network(n, seed)
        states = fresh_states(network, repeats + COLD_STARTS, seed)
        second_states = fresh_states(network, repeats + COLD_STARTS, seed + 1_000_003)
        rows = [r for r in rows_for(strategies, backends) if r.name not in stopped]
        energy = {b.name: float(i) for i, b in enumerate(network.behaviours)}
        targets, second_targets = [], []
        for state, second in zip(states, second_states, strict=True):
            links = build_links(network.behaviours, network.goals, state)
            targets.append([link.target for link in links])
            links = build_links(network.behaviours, network.goals, second)
            second_targets.append([link.target for link in links])
        for row in rows:
            row.links = len(targets[0])  # every row decides on the same active links
        for cold in range(COLD_STARTS):  # interleaved across rows, like the repeats
            for row in rows:
                if row.strategy is not None:
                    first_decision(network, row, states[cold])
        baseline = next(r for r in rows if r.strategy is None)
        baseline.times = []
        gc.collect()
        for r in range(COLD_STARTS, repeats + COLD_STARTS):
            shift = r % len(rows)
            for row in rows[shift:] + rows[:shift]:
                if row.strategy is None:
                    baseline.times.append(time_baseline(targets[r], energy))
                    baseline.warm_times.append(time_baseline(second_targets[r], energy))
                else:
                    time_decision(row, states[r])
                    time_decision(row, second_states[r], row.warm_times)
        base = statistics.median(baseline.times)
        warm_base = statistics.median(baseline.warm_times)
        for row in rows:
            assert row.times is not None
            seconds = statistics.median(row.times)
            warm = statistics.median(row.warm_times)
            result: dict[str, object] = {
                "strategy": row.name,
                "behaviours": n,
                "links": row.links,
                "first_ms": row.first * 1e3 if row.first is not None else None,
                "median_ms": seconds * 1e3,
                "ratio": seconds / base if base > 0 else None,
                "b2b_ms": warm * 1e3,
                "b2b_ratio": warm / warm_base if warm_base > 0 else None,
                "first_ratio": row.first / base if row.first is not None and base > 0 else None,
                "us_per_link": seconds * 1e6 / row.links if row.links else None,
                "growth_per_behaviour": None,
                "growth_per_link": None,
                "target_ratio": TARGET_RATIOS.get((row.name, n)),
            }
            if row.name in previous:
                n1, l1, t1 = previous[row.name]
                result["growth_per_behaviour"] = growth(t1, seconds, n1, n)
                result["growth_per_link"] = growth(t1, seconds, l1, row.links)
            results.append(result)
            previous[row.name] = (n, row.links, seconds)
            if seconds > budget:
                stopped.add(row.name)
            row.engine = None
        del network, states, targets
    order = {row.name: i for i, row in enumerate(rows_for(strategies, backends))}
    results.sort(key=lambda r: (order[str(r["strategy"])], int(str(r["behaviours"]))))
    return results


def _fmt(value: object, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def _clock_name() -> str:
    return next(name for name, clock in CLOCKS.items() if clock is _clock_of["clock"])


def print_table(rows: Sequence[dict[str, object]], repeats: int, seed: int) -> None:
    print(
        f"One decision = build links + 1 spreading iteration (max_iterations=1) + select, "
        f"from zero activation, on a fresh random state per repeat; median of {repeats} "
        f"interleaved repeats; first = median of {COLD_STARTS} first decisions, each on a "
        f"cold start; × = ratio to the (baseline) median of the same size in this run; "
        f"b2b = the decision right after, on a second fresh state (its × to the baseline's "
        f"own second pass); "
        f"clock {_clock_name()}; network seed {seed}, Python {sys.version.split()[0]}."
    )
    header = (
        f"{'strategy':<22}{'behaviours':>11}{'links':>8}{'first ms':>10}{'first ×':>9}"
        f"{'median ms':>11}{'×':>7}{'b2b ms':>9}{'b2b ×':>7}{'growth/link':>13}  target"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        target = r["target_ratio"]
        verdict = ""
        if isinstance(target, float):
            ratio, first = r["ratio"], r["first_ratio"]
            assert isinstance(ratio, float) and isinstance(first, float)
            ok = ratio <= target and first <= FIRST_RATIO
            verdict = f"≤ {target:g}×, first ≤ {FIRST_RATIO:g}×: {'met' if ok else 'MISSED'}"
        print(
            f"{r['strategy']!s:<22}{r['behaviours']!s:>11}{r['links']!s:>8}"
            f"{_fmt(r['first_ms'], '.1f'):>10}{_fmt(r['first_ratio'], '.1f'):>9}"
            f"{_fmt(r['median_ms'], '.3f'):>11}{_fmt(r['ratio'], '.2f'):>7}"
            f"{_fmt(r['b2b_ms'], '.3f'):>9}{_fmt(r['b2b_ratio'], '.2f'):>7}"
            f"{_fmt(r['growth_per_link'], '.2f'):>13}  {verdict}"
        )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10,100,1000,10000", help="comma-separated")
    parser.add_argument("--strategies", default=None, help="comma-separated; default: all")
    parser.add_argument(
        "--backends", default="numpy,python", help="comma-separated, for the Maes family"
    )
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--budget", type=float, default=10.0, help="seconds; skip larger sizes beyond it"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="wall", help="what is timed")
    parser.add_argument(
        "--split", action="store_true", help="instead: where a decision's time goes (cProfile)"
    )
    args = parser.parse_args(argv)
    _clock_of["clock"] = CLOCKS[args.clock]
    sizes = sorted({int(s) for s in args.sizes.split(",") if s.strip()})
    present = available_strategies()
    if args.strategies:
        wanted = [Strategy(s.strip()) for s in args.strategies.split(",") if s.strip()]
    else:
        wanted = list(Strategy)
    skipped = [s.value for s in wanted if s not in present]
    strategies = [s for s in wanted if s in present]
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    if args.split:
        for n in sizes:
            network = random_network(n, args.seed)
            for strategy in strategies:
                shares = split(network, strategy, args.repeats, args.seed)
                parts = ", ".join(f"{k} {v * 100:.0f} %" for k, v in shares.items() if v)
                print(f"{strategy.value} at {n}: {parts}")
        return 0
    for strategy in strategies:  # import the code first: a first decision builds data only
        get_spreader(strategy)
    start = time.perf_counter()
    kernels.warm()  # once per process, like the service's start: not a network's first decision
    compile_s = time.perf_counter() - start
    rows = run(sizes, strategies, args.repeats, args.seed, args.budget, backends=backends)
    if args.json:
        document = {
            "decision": "build links + 1 spreading iteration (max_iterations=1) + select, "
            "fresh random state per repeat",
            "first_decision": "cold start: also builds arrays.LinkPool / links.PropositionIndex",
            "ratio": "median / (baseline) median of the same size, same run",
            "repeats": args.repeats,
            "seed": args.seed,
            "clock": args.clock,
            "python": sys.version.split()[0],
            "compiled_loops": kernels.available(),
            "compile_s": compile_s,
            "skipped": skipped,
            "rows": rows,
        }
        print(json.dumps(document, indent=2))
    else:
        print_table(rows, args.repeats, args.seed)
        loops = "on" if kernels.available() else "off (DBN_KERNELS=0 or no numba)"
        print(f"compiled loops {loops}; readied in {compile_s:.2f} s before the first row")
        if skipped:
            print(f"skipped (module not present yet): {', '.join(skipped)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
