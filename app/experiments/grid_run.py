"""One grid-world run, recorded tick by tick, with its summary (`dbn run` on a grid scenario).

`run_grid(spec, ticks=N, seed=S)` returns the JSON document

    {"ticks": [{"tick", "selected", "energies", "state", "position", "path", "learned",
                "goal_changes", "committed", "action_ok", "faults", "avoided"}, ...],
     "summary": {"ticks", "completed_goals", "all_goals_completed", "objective",
                 "objective_completed", "objective_tick", "optimal_ticks",
                 "ratio_to_optimal", "oscillation", "stuck", "failed_goals",
                 "motivation_order", "failures", "faults", "tags_rejected", "agent"}}

`faults` counts the injected faults of table 3-1 by kind (scenario key `faults`,
`app.sim.faults`); each tick's `faults` lists those injected in that tick.

`completed_goals` are in completion order; `failed_goals` name the goals that failed, in
the order they first failed; `stuck` is `app.experiments.stuck`'s finding (oscillation
is one kind of stuck). `motivation_order` judges item 7 of issue 7 ("among goals whose
behaviours are known and equally reachable, the most wanted is done first"): for every
objective goal B completed at tick t and every objective goal A wanted more
(m(A) > m(B)) that was known together with B (A became reachable with what the robot
knew, its distance finite without exploring, no later than B did, and B before t), the
pair is in order when A was completed before B. A goal found only after the robot is
already under way for a less wanted one does not count against the order. It is
`{"in_order", "pairs", "follows"}` (`follows`: every pair in order; null when there is
no pair). `agent` is `network` or `planner` (`--agent`).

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
from app.agent.hierarchy import flatten_entries
from app.agent.ontology import Ontology
from app.agent.planner_agent import PlannerAgent
from app.agent.tags import WirelessTagManager, expiry_reason
from app.engine.vocabulary import GoalStatus
from app.experiments.oscillation import detect_oscillation, progress_flags
from app.experiments.stuck import detect_stuck
from app.scenarios.schema import ScenarioSpec
from app.sim.planner import optimal_plan


def optimal_ticks(spec: ScenarioSpec, seed: int) -> int | None:
    """The omniscient optimum for the objective of `spec` with the placement of `seed`.

    It knows every object's last tag (a script's `write_tag` applied) and every ontology
    (the scenario's, then the tags' in object order, each entry taken as accepted)."""
    agent = Agent.from_scenario(spec, seed=seed)
    manager = WirelessTagManager(agent.world_spec.max_tag_bytes)
    behaviours = flatten_entries(spec.behaviours)
    internal = list(spec.state)
    conditions = {g.name: g.condition or g.name for g in spec.goals}
    written = {e.object: e.tag for e in agent.script if e.action == "write_tag"}
    ontology = Ontology()
    if spec.ontology is not None:
        ontology.merge(spec.ontology, source=None)
    for obj in agent.sim.config.objects:
        raw = written.get(obj.id, obj.tag)
        tag, _reason = manager.parse(obj.id, raw) if raw is not None else (None, "")
        if tag is None or expiry_reason(tag, 0, agent.clock) is not None:
            continue
        internal += tag.propositions
        for g in tag.goals:
            conditions.setdefault(g.name, g.condition or g.name)
        behaviours += flatten_entries(tag.behaviours)
        if tag.ontology is not None:
            ontology.merge(tag.ontology, source=None)
    expand = None
    if ontology and agent.use_ontology:
        names = list(agent.object_names.values())
        behaviours = [ontology.behaviour(b, names) for b in behaviours]
        internal = [ontology.canonicalise(p) for p in internal]
        conditions = {k: ontology.canonicalise(c) for k, c in conditions.items()}
        expand = ontology.expand
    objective = agent.world_spec.objective or [
        name for name, cond in conditions.items() if counts_for_objective(cond)
    ]
    if not objective or any(name not in conditions for name in objective):
        return None
    cells = {o.id: o.cell for o in agent.sim.state().objects if o.cell is not None}
    plan = optimal_plan(
        agent.sim.config,
        cells,
        behaviours,
        internal,
        [conditions[n] for n in objective],
        expand=expand,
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
    "avoided",
)
"""The fields of `TickResult.as_dict` a run records per tick, in this order."""
HIERARCHY_KEYS = ("subnetworks", "executed", "succeeded")
"""Recorded too in ticks where a sub-network ran (`app.agent.hierarchy`)."""


def _tick_record(r: TickResult) -> dict[str, Any]:
    data = r.as_dict()
    record = {key: data[key] for key in TICK_KEYS}
    record.update((key, data[key]) for key in HIERARCHY_KEYS if key in data)
    return record


def run_grid(
    spec: ScenarioSpec,
    *,
    ticks: int | None,
    seed: int,
    stop: Literal["all", "objective"] = "all",
    record_ticks: bool = True,
    optimum: bool = True,
    agent_kind: Literal["network", "planner"] = "network",
) -> dict[str, Any]:
    """Run a grid scenario; the `dbn run --json` document (module docstring).

    `optimum=False` skips the omniscient planner (`optimal_ticks` and the ratio are null).
    """
    limit = spec.ticks if ticks is None else ticks
    if limit < 1:
        raise ValueError("ticks must be at least 1")
    factory = PlannerAgent if agent_kind == "planner" else Agent
    agent = factory.from_scenario(spec, seed=seed)
    initial = _progress(agent)
    records: list[dict[str, Any]] = []
    selected: list[str | None] = []
    progress: list[Hashable] = []
    rejected: list[dict[str, str]] = []
    objective_tick: int | None = None
    progressed: list[tuple[str, ...]] = []
    taking_part: list[tuple[str, ...]] = []
    completed_at: dict[str, int] = {}
    failed_goals: list[str] = []
    for _ in range(limit):
        result = agent.tick()
        if record_ticks:
            records.append(_tick_record(result))
        selected.append(result.selected)
        progress.append(_progress(agent))
        progressed.append(result.progressed)
        taking_part.append(result.taking_part)
        for change in result.goal_changes:
            name = str(change["goal"])
            if change["change"] == "completed":
                completed_at[name] = result.tick
            elif change["change"] == "failed" and name not in failed_goals:
                failed_goals.append(name)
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
        "stuck": detect_stuck(progressed, taking_part, selected, window=agent.window).as_dict(),
        "failed_goals": failed_goals,
        "motivation_order": motivation_order(agent, completed_at),
        "failures": agent.failures,
        "faults": dict(agent.sim.faults.counts),
        "tags_rejected": rejected,
        "seed": seed,
        "agent": agent_kind,
    }
    return {"ticks": records, "summary": summary}


def motivation_order(agent: Agent, completed_at: dict[str, int]) -> dict[str, Any]:
    """`{"in_order", "pairs", "follows"}` (module docstring)."""
    goals = {n: g for n, g in agent.manager.goals.items() if counts_for_objective(g.condition)}
    reachable = {
        n: p.reachable_tick
        for n, p in agent.progress.goals.items()
        if n in goals and p.reachable_tick is not None
    }
    pairs = in_order = 0
    for b, t in completed_at.items():
        if b not in goals or b not in reachable or reachable[b] >= t:
            continue
        for a, r in reachable.items():
            if a == b or goals[a].motivation <= goals[b].motivation or r > reachable[b]:
                continue
            pairs += 1
            done = completed_at.get(a)
            in_order += done is not None and done <= t
    return {
        "in_order": in_order,
        "pairs": pairs,
        "follows": None if pairs == 0 else in_order == pairs,
    }
