"""Many seeded runs of one grid scenario (`dbn sweep SCENARIO --seeds 50`).

Each seed draws a new random object placement. A run succeeds when the scenario's
objective goals are completed within the tick limit; runs stop as soon as they succeed.
The summary reports the success rate, the ticks of the successful runs (median, 90th
percentile), the median ratio to the omniscient optimum, how many runs oscillated, and
`per_seed`: one run summary per seed (`seed`, `success`, `ticks`, `completed_goals` in
completion order, `failed_goals`, `stuck`, `oscillation`, `faults`, `optimal_ticks`,
`ratio_to_optimal`, `motivation_order`, `classification`).
Every failed run is classified (`failed_runs`): `stuck` (its stuck stretch,
`app.experiments.stuck`, lasts to the tick limit) or `progressing` (some goal was still
progressing in the last W ticks). `motivation_order` is the fraction of runs with at
least one comparable pair of goals (`app.experiments.grid_run.motivation_order`) whose
completion order follows motivation (null when no run has such a pair). `agent_kind`
runs the behaviour network or the same-knowledge planner agent (`--agent`).

Runs are independent and each is reproducible from scenario, seed and parameters, so they
go to one `concurrent.futures.Executor` (`app.experiments.executors`: in this process, a
process pool of `workers`, or a Dask cluster) with results identical seed by seed to a
serial sweep. `optimum=False` skips the omniscient planner (`optimal_ticks` and the ratios are
then null). A tqdm progress bar goes to `progress` (the CLI passes standard error only when
it is a terminal, and not with ``--quiet``, so CI logs get no ``\r`` frames).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable
from concurrent.futures import Executor
from typing import Any, Literal, TextIO

from tqdm import tqdm

from app.experiments.executors import open_executor
from app.experiments.grid_run import run_grid
from app.scenarios.schema import ScenarioSpec


def percentile(values: list[float], q: float) -> float | None:
    """The q-th percentile (0–100) with linear interpolation between closest ranks."""
    if not values:
        return None
    ordered = sorted(values)
    rank = (len(ordered) - 1) * q / 100
    low, high = math.floor(rank), math.ceil(rank)
    return ordered[low] + (ordered[high] - ordered[low]) * (rank - low)


AgentKind = Literal["network", "planner"]


def run_seed(
    spec: ScenarioSpec,
    seed: int,
    ticks: int | None = None,
    optimum: bool = True,
    agent_kind: AgentKind = "network",
) -> dict[str, Any]:
    """One seed's run summary as `per_seed` keeps it (module docstring)."""
    s = run_grid(
        spec,
        ticks=ticks,
        seed=seed,
        stop="objective",
        record_ticks=False,
        optimum=optimum,
        agent_kind=agent_kind,
    )["summary"]
    if s["objective_completed"]:
        classification = "success"
    else:
        classification = "stuck" if s["stuck"]["until_end"] else "progressing"
    return {
        "seed": seed,
        "success": s["objective_completed"],
        "ticks": s["objective_tick"] if s["objective_completed"] else s["ticks"],
        "completed_goals": list(s["completed_goals"]),
        "failed_goals": s["failed_goals"],
        "stuck": s["stuck"],
        "oscillation": s["oscillation"],
        "faults": s["faults"],
        "optimal_ticks": s["optimal_ticks"],
        "ratio_to_optimal": s["ratio_to_optimal"],
        "motivation_order": s["motivation_order"]["follows"],
        "classification": classification,
    }


def sweep(
    spec: ScenarioSpec,
    seeds: Iterable[int],
    *,
    ticks: int | None = None,
    progress: TextIO | None = None,
    workers: int = 1,
    optimum: bool = True,
    agent_kind: AgentKind = "network",
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Run `spec` once per seed; the summary document of `dbn sweep --json`.

    The runs go to `executor` when given (it stays open), else to a serial or process-pool
    one of `workers` opened for this sweep; the results are collected in seed order.
    """
    seeds = list(seeds)
    if workers < 1:
        raise ValueError("workers must be at least 1")
    if executor is None:
        with open_executor(None, max(1, min(workers, len(seeds)))) as own:
            return sweep(
                spec,
                seeds,
                ticks=ticks,
                progress=progress,
                optimum=optimum,
                agent_kind=agent_kind,
                executor=own,
            )
    jobs = [executor.submit(run_seed, spec, seed, ticks, optimum, agent_kind) for seed in seeds]
    runs: list[dict[str, Any]] = []
    with tqdm(
        total=len(seeds), file=progress, desc=spec.name, unit="run", disable=progress is None
    ) as bar:
        for job in jobs:
            runs.append(job.result())
            bar.update(1)
    wins = [r for r in runs if r["success"]]
    judged = [r for r in runs if r["motivation_order"] is not None]
    win_ticks = [float(r["ticks"]) for r in wins]
    ratios = [float(r["ratio_to_optimal"]) for r in wins if r["ratio_to_optimal"] is not None]
    return {
        "scenario": spec.name,
        "runs": len(runs),
        "success_rate": len(wins) / len(runs) if runs else 0.0,
        "ticks_median": statistics.median(win_ticks) if win_ticks else None,
        "ticks_p90": percentile(win_ticks, 90),
        "ratio_to_optimal_median": statistics.median(ratios) if ratios else None,
        "oscillations": sum(1 for r in runs if r["oscillation"]["detected"]),
        "failed_runs": {
            kind: sum(1 for r in runs if r["classification"] == kind)
            for kind in ("stuck", "progressing")
        },
        "motivation_order": (
            sum(1 for r in judged if r["motivation_order"]) / len(judged) if judged else None
        ),
        "agent": agent_kind,
        "per_seed": runs,
    }
