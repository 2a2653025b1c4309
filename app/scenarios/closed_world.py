"""Running a scenario in a closed (symbolic) world, and spreading without acting.

In a closed world the state changes only by the selected behaviour's add and delete
lists: S' = (S − del) ∪ add. A goal whose condition becomes true is completed and stops
injecting energy. The run ends when every goal is completed or the tick limit is hit.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from app.engine.vocabulary import GoalStatus, Strategy
from app.scenarios.build import initial_state, network_from_spec
from app.scenarios.schema import ScenarioSpec


def run_closed_world(
    spec: ScenarioSpec,
    *,
    ticks: int | None = None,
    seed: int | None = None,
    strategy: Strategy | str | None = None,
) -> dict[str, Any]:
    """`dbn run --json` document: one record per tick and a summary."""
    network = network_from_spec(spec, seed=seed, strategy=strategy)
    by_name = {b.name: b for b in network.behaviours}
    state = initial_state(spec)
    limit = ticks if ticks is not None else spec.ticks
    records: list[dict[str, Any]] = []
    completed: list[str] = []

    def refresh_goals() -> None:
        goals = []
        for goal in network.goals:
            if goal.status is GoalStatus.ACTIVE and goal.key in state.keys:
                completed.append(goal.name)
                goals.append(replace(goal, status=GoalStatus.COMPLETED))
            else:
                goals.append(goal)
        network.goals = tuple(goals)

    refresh_goals()
    for tick in range(1, limit + 1):
        if network.goals and all(g.status is GoalStatus.COMPLETED for g in network.goals):
            break
        decision = network.decide(state)
        if decision.selected is not None:
            chosen = by_name[decision.selected]
            state = state.apply(chosen.add, chosen.delete)
        records.append(
            {
                "tick": tick,
                "selected": decision.selected,
                "energies": dict(decision.energy_dict),
                "state": state.names(),
                "threshold": decision.threshold,
                "iterations": decision.iterations,
                "contributions": [c.as_dict() for c in decision.contributions],
            }
        )
        refresh_goals()
    all_done = bool(network.goals) and all(g.status is GoalStatus.COMPLETED for g in network.goals)
    return {
        "scenario": spec.name,
        "strategy": network.strategy.value,
        "seed": spec.seed if seed is None else seed,
        "ticks": records,
        "summary": {
            "ticks": len(records),
            "completed_goals": completed,
            "all_goals_completed": all_done,
            "sequence": [r["selected"] for r in records],
        },
    }


def spread_iterations(
    spec: ScenarioSpec,
    iterations: Iterable[int],
    *,
    seed: int | None = None,
    strategy: Strategy | str | None = None,
) -> dict[str, Any]:
    """Energies after each requested number of iterations (cumulative), acting on nothing."""
    wanted = sorted(set(iterations))
    if not wanted or wanted[0] < 1:
        raise ValueError("iterations must be positive integers")
    network = network_from_spec(spec, seed=seed, strategy=strategy)
    state = initial_state(spec)
    done = 0
    out: dict[str, dict[str, float]] = {}
    for n in wanted:
        energies = network.spread(state, n - done)
        done = n
        out[str(n)] = energies
    return {"scenario": spec.name, "strategy": network.strategy.value, "iterations": out}
