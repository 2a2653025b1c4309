"""Where a numpy `maes` decision's time goes, warm and right after other work.

Run from the project root:

    .venv/bin/python -m benchmarks.bench_parts [--size 1000] [--repeats 100]

On `bench_decision`'s network, each repeat takes a fresh state and walks through the
parts of `BehaviourNetwork.decide` one by one, timing each: the view (the state's truth
vector and executable behaviours), the iteration (with the compiled loops one
`kernels.step`, its plan kept inside), the selection; then what a decision makes only
when it is read: the energies as a dictionary, the plan's arrays and the selected
behaviour's contributions (which read the plan). Repeats alternate between warm (the
same parts just ran on another state) and cold (right after one `maes/python` decision
on the state, as in `bench_decision`'s interleaved rows); medians in µs. Beside them, the
baseline pass of `bench_decision` (one dictionary read per active link) in the same two
conditions.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict

from app.engine import kernels
from app.engine.arrays import plan_arrays, spread_arrays
from app.engine.links import build_links
from app.engine.network import BehaviourNetwork, Parameters, energy_dict
from benchmarks.bench_decision import fresh_states, random_network, time_baseline

PARTS = ("view", "iteration", "selection")
ON_REQUEST = ("energies dict", "plan", "contributions")
"""Parts a decision makes only when something reads them (not in "decision")."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=100)
    args = parser.parse_args(argv)
    network = random_network(args.size, 0)
    states = fresh_states(network, args.repeats + 1, 7)

    def engine(options: dict[str, str]) -> BehaviourNetwork:
        return BehaviourNetwork(
            network.behaviours,
            network.goals,
            strategy="maes",
            params=Parameters(max_iterations=1),
            options=options,
        )

    fast, python = engine({}), engine({"backend": "python"})
    kernels.warm()
    fast.decide(states[0])
    python.decide(states[0])
    energy = {b.name: 0.0 for b in network.behaviours}
    clock = time.perf_counter
    times: dict[tuple[str, str], list[float]] = defaultdict(list)
    every_targets = [
        [link.target for link in build_links(network.behaviours, network.goals, state)]
        for state in states
    ]
    for r, state in enumerate(states[1:]):
        condition = "cold" if r % 2 else "warm"
        targets = every_targets[r + 1]
        if condition == "cold":
            python.activation = {}
            python.decide(state)
        else:
            fast.activation = {}
            fast.decide(states[r])
        fast.activation = {}
        marks = [clock()]
        view = fast.view(state)
        marks.append(clock())
        step = spread_arrays(view, {}, fast.params, fast.spread_options)
        fast.activation = step.activation
        marks.append(clock())
        _bonus, selected = fast._select(view, fast.params.theta, (), 0.0)
        marks.append(clock())
        energy_dict(fast._energies(view))
        marks.append(clock())
        plan_arrays(view, fast.params, fast.spread_options)
        marks.append(clock())
        if selected is not None:
            step.contributions.get(selected)
        marks.append(clock())
        for part, start, end in zip((*PARTS, *ON_REQUEST), marks, marks[1:], strict=False):
            times[condition, part].append(end - start)
        times[condition, "decision"].append(marks[len(PARTS)] - marks[0])
        if condition == "cold":
            python.activation = {}
            python.decide(state)
        times[condition, "baseline"].append(time_baseline(targets, energy))
    loops = "on" if kernels.available() else "off"
    print(
        f"maes (numpy backend, compiled loops {loops}) at {args.size} behaviours: median µs "
        f"of {args.repeats // 2} repeats each, warm and right after a maes/python decision"
    )
    print(f"{'part':<16}{'warm':>10}{'cold':>10}{'cold/warm':>11}")
    for part in (*PARTS, "decision", *ON_REQUEST, "baseline"):
        warm = statistics.median(times["warm", part]) * 1e6
        cold = statistics.median(times["cold", part]) * 1e6
        print(f"{part:<16}{warm:>10.1f}{cold:>10.1f}{cold / warm if warm else 0:>10.1f}×")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
