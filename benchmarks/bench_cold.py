"""What other work does to the next microseconds: small operations, warm and after it.

Run from the project root:

    .venv/bin/python -m benchmarks.bench_cold [--repeats 200]

Each operation is timed right after itself (warm: its code and data in the caches) and
right after one of two kinds of other work: allocating and dropping 200 000 small dicts
(about what one `maes/python` decision at 1 000 behaviours does to memory) or one
`maes/python` decision itself on a fresh state (`bench_decision`'s network at 1 000
behaviours). Medians of interleaved repeats, in µs, and the ratio to warm. The operations
are what a numpy decision is made of (a call into the compiled loops that does nothing,
two different ones, a small `np.zeros`, a gather, 500 dictionary reads) and
`bench_decision`'s baseline (a dictionary read per link).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.engine import kernels
from app.engine.network import BehaviourNetwork, Parameters
from benchmarks.bench_decision import fresh_states, random_network, time_baseline


def _median_us(samples: list[float]) -> float:
    return statistics.median(samples) * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args(argv)
    network = random_network(1000, 0)
    states = fresh_states(network, args.repeats + 1, 1)
    python = BehaviourNetwork(
        network.behaviours,
        network.goals,
        params=Parameters(max_iterations=1),
        options={"backend": "python"},
    )
    python.decide(states[0])
    energy = {b.name: float(i) for i, b in enumerate(network.behaviours)}
    names = [b.name for b in network.behaviours]
    targets = [names[i % len(names)] for i in range(5914)]
    keys = names[::2]
    index = np.random.default_rng(0).integers(0, 1000, 10_000)
    source = np.zeros(1001)
    counter = iter(range(10**9))

    def allocate() -> None:
        junk = [{"a": i} for i in range(200_000)]
        del junk

    def decide() -> None:
        python.activation = {}
        python.decide(states[1 + next(counter) % args.repeats])

    kernels.warm()
    one, no = np.zeros(1), np.zeros(1, np.bool_)
    operations: dict[str, Callable[[], Any]] = {
        "compiled call (no work)": lambda: kernels.best(one, no, 0.0, 0.0),
        "two compiled calls": lambda: (
            kernels.best(one, no, 0.0, 0.0),
            kernels.above(one, no, 0.0, 0.0),
        ),
        "np.zeros(1000, bool)": lambda: np.zeros(1000, np.bool_),
        "gather of 10 000": lambda: source.take(index),
        "500 dict reads": lambda: [energy.get(k) for k in keys],
        "baseline (5 914 reads)": lambda: time_baseline(targets, energy),
    }
    before: dict[str, Callable[[], None] | None] = {
        "warm": None,  # the operation itself, once, untimed
        "after allocating": allocate,
        "after a python decision": decide,
    }
    times: dict[tuple[str, str], list[float]] = {(o, b): [] for o in operations for b in before}
    for _ in range(args.repeats):
        for b, work in before.items():
            for o, op in operations.items():
                (work or op)()
                start = time.perf_counter()
                op()
                times[(o, b)].append(time.perf_counter() - start)
    print(f"µs, median of {args.repeats} interleaved repeats; × = ratio to warm")
    header = f"{'operation':<26}" + "".join(f"{b:>26}" for b in before)
    print(header)
    print("-" * len(header))
    for o in operations:
        warm = _median_us(times[(o, "warm")])
        cells = []
        for b in before:
            us = _median_us(times[(o, b)])
            cells.append(f"{us:>17.1f} ({us / warm:>4.1f}×)")
        print(f"{o:<26}" + "".join(f"{c:>26}" for c in cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
