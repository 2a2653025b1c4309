"""One grid-world run, recorded tick by tick, with its summary (`dbn run` on a grid scenario).

`run_grid(spec, ticks=N, seed=S)` returns the JSON document

    {"ticks": [{"tick", "selected", "energies", "state", "position", "path", "learned",
                "goal_changes", "committed", "action_ok", "faults"}, ...],
     "summary": {"ticks", "completed_goals", "all_goals_completed", "objective",
                 "objective_completed", "objective_tick", "optimal_ticks",
                 "ratio_to_optimal", "oscillation", "failures", "faults", "tags_rejected"}}

`faults` counts the injected faults of table 3-1 by kind (scenario key `faults`,
`app.sim.faults`); each tick's `faults` lists those injected in that tick.

The run stops when every goal (the robot's `Explore` included) is completed, when the
tick limit is reached, or, with ``stop="objective"``, as soon as the scenario's objective
goals are completed (the sweep's setting). `ratio_to_optimal` is the tick at which the
objective was completed divided by the omniscient planner's optimum for the same object
placement (`app.sim.planner`): 1.0 would be a robot that knew everything from the start.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any, Literal

from app.agent.agent import Agent, TickResult, counts_for_objective
from app.agent.tags import WirelessTagManager
from app.engine.vocabulary import GoalStatus
from app.experiments.oscillation import detect_oscillation, progress_flags
from app.scenarios.build import behaviour_from_spec
from app.scenarios.schema import ScenarioSpec
from app.sim.planner import optimal_plan


def optimal_ticks(spec: ScenarioSpec, seed: int) -> int | None:
    """The omniscient optimum for the objective of `spec` with the placement of `seed`."""
    agent = Agent.from_scenario(spec, seed=seed)
    manager = WirelessTagManager(agent.world_spec.max_tag_bytes)
    behaviours = [behaviour_from_spec(b) for b in spec.behaviours]
    internal = list(spec.state)
    conditions = {g.name: g.condition or g.name for g in spec.goals}
    for obj in agent.sim.config.objects:
        tag, _reason = manager.parse(obj.id, obj.tag) if obj.tag is not None else (None, "")
        if tag is None:
            continue
        internal += tag.propositions
        for g in tag.goals:
            conditions.setdefault(g.name, g.condition or g.name)
        behaviours += [b.to_behaviour() for b in tag.behaviours]
    objective = agent.world_spec.objective or [
        name for name, cond in conditions.items() if counts_for_objective(cond)
    ]
    if not objective or any(name not in conditions for name in objective):
        return None
    cells = {o.id: o.cell for o in agent.sim.state().objects if o.cell is not None}
    plan = optimal_plan(
        agent.sim.config, cells, behaviours, internal, [conditions[n] for n in objective]
    )
    return plan.ticks if plan is not None else None


def _progress(agent: Agent) -> Hashable:
    """What counts as the world advancing, for oscillation detection."""
    completed = tuple(
        sorted(n for n, g in agent.manager.goals.items() if g.status is GoalStatus.COMPLETED)
    )
    return (
        frozenset(agent.env.internal),
        agent.sim.hand,
        agent.sim.memory.unknown,
        len(agent.manager.goals),
        len(agent.manager.behaviours),
        completed,
    )


def _completion_order(agent: Agent) -> list[str]:
    """The completed goals in the order they were (first) completed."""
    done = [n for n, g in agent.manager.goals.items() if g.status is GoalStatus.COMPLETED]
    return sorted(done, key=lambda n: agent.event_ticks.get(f"{n}:completed", 0))


TICK_KEYS = (
    "tick",
    "selected",
    "energies",
    "state",
    "position",
    "path",
    "learned",
    "goal_changes",
    "committed",
    "action_ok",
    "faults",
)
"""The fields of `TickResult.as_dict` a run records per tick, in this order."""


def _tick_record(r: TickResult) -> dict[str, Any]:
    data = r.as_dict()
    return {key: data[key] for key in TICK_KEYS}


def run_grid(
    spec: ScenarioSpec,
    *,
    ticks: int | None,
    seed: int,
    stop: Literal["all", "objective"] = "all",
    record_ticks: bool = True,
    optimum: bool = True,
) -> dict[str, Any]:
    """Run a grid scenario; the `dbn run --json` document (module docstring).

    `optimum=False` skips the omniscient planner (`optimal_ticks` and the ratio are null).
    """
    limit = spec.ticks if ticks is None else ticks
    if limit < 1:
        raise ValueError("ticks must be at least 1")
    agent = Agent.from_scenario(spec, seed=seed)
    initial = _progress(agent)
    records: list[dict[str, Any]] = []
    selected: list[str | None] = []
    progress: list[Hashable] = []
    rejected: list[dict[str, str]] = []
    objective_tick: int | None = None
    for _ in range(limit):
        result = agent.tick()
        if record_ticks:
            records.append(_tick_record(result))
        selected.append(result.selected)
        progress.append(_progress(agent))
        rejected += [dict(r) for r in result.tags_rejected]
        if objective_tick is None and agent.objective_completed():
            objective_tick = result.tick
            if stop == "objective":
                break
        if agent.all_goals_completed():
            break
    best = optimal_ticks(spec, seed) if optimum else None
    ratio = (
        objective_tick / best
        if objective_tick is not None and best is not None and best > 0
        else None
    )
    summary = {
        "scenario": spec.name,
        "ticks": agent.tick_count,
        "completed_goals": _completion_order(agent),
        "all_goals_completed": agent.all_goals_completed(),
        "objective": agent.objective(),
        "objective_completed": objective_tick is not None,
        "objective_tick": objective_tick,
        "optimal_ticks": best,
        "ratio_to_optimal": ratio,
        "oscillation": detect_oscillation(selected, progress_flags(progress, initial)).as_dict(),
        "failures": agent.failures,
        "faults": dict(agent.sim.faults.counts),
        "tags_rejected": rejected,
        "seed": seed,
    }
    return {"ticks": records, "summary": summary}
