"""What-if, the motivation a behaviour needs, and fork (issue 9, item 3).

Every question is answered on a copy of the agent, never on the run:

- the state of a tick T is the agent just before it made T (`app.web.past.agent_before`,
  rebuilt from the store), or, with no tick given, the current agent (its snapshot taken
  under the runner's lock), which then decides its next tick;
- the change is laid over it: ``params`` and ``options`` over the run's scenario (the
  copy is restored from the state's snapshot under the changed scenario, validated as a
  scenario is: unknown names get a "did you mean"), ``motivations`` set as a person
  would (``set_motivation``, 0 to 1);
- the copy makes the tick; its decision record is returned in the shape of
  ``GET /api/ticks/{tick}`` (`app.web.decisions.live_view`).

**The motivation a behaviour needs** (`needed_motivation`): the decision is a step
function of one goal's motivation m ∈ [0, 1], so it is found by search: a scan of
`SCAN_POINTS` evenly spaced values (0, 0.05, …, 1), then bisection between the first
winning value and the scanned value before it, to `TOLERANCE`; the answer is the
smallest motivation found at which B wins, or "never" when it wins at no scanned value
(a win narrower than the scan step can be missed: the answer says so).

**Fork** (`fork_run`): the changed copy's snapshot becomes a new run that starts after
tick T − 1 (its first tick is T), with ``origin_run_id``, ``origin_tick`` and the change
(``overrides``) recorded; the runner adopts it as the current run, as a reset does.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from app.scenarios.schema import ParamsSpec, ScenarioSpec
from app.store import repository
from app.web.decisions import capture, live_view
from app.web.past import NotRebuildableError, agent_before, run_spec
from app.web.recorder import Adopted, recording, with_overrides

if TYPE_CHECKING:
    from app.web.deps import ServiceState
    from app.web.runner import AgentLike

SCAN_POINTS = 21
TOLERANCE = 1e-3


class WhatIfError(ValueError):
    """A change that cannot be applied (unknown goal, parameter or option; bad value)."""


@dataclass(frozen=True)
class Change:
    """What a what-if or a fork changes."""

    motivations: Mapping[str, float] = field(default_factory=dict)
    params: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "motivations": dict(self.motivations),
            "params": dict(self.params),
            "options": dict(self.options),
        }


@dataclass
class State:
    """The snapshot a question starts from: the agent before `tick` of `run_id`."""

    run_id: int
    tick: int
    spec: ScenarioSpec
    snapshot: dict[str, Any]
    overrides: dict[str, Any] | None


async def state_of(service: ServiceState, tick: int | None) -> State:
    """The state of `tick` of the current run (None: the current agent, before its next
    tick); `NotRebuildableError` when the store cannot rebuild it."""
    import asyncio

    runner = service.runner
    if tick is None:
        async with runner.lock:
            snapshot = runner.agent.snapshot()
            now, spec, run_id = runner.agent_tick, runner.spec, runner.run_id
        assert spec is not None
        with service.sessions() as session:
            run = repository.get_run(session, run_id=run_id)
            overrides = None if run is None else run.overrides
        return State(run_id, now + 1, spec, snapshot, overrides)
    rebuilt = await asyncio.to_thread(agent_before, service, runner.run_id, tick)
    return State(
        rebuilt.run.id, tick, rebuilt.spec, rebuilt.agent.snapshot(), rebuilt.run.overrides
    )


def changed_spec(spec: ScenarioSpec, change: Change) -> ScenarioSpec:
    """`spec` with the change's params and options (`WhatIfError` on a bad name or value)."""
    known = list(ParamsSpec.model_fields)
    for key in change.params:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise WhatIfError(f"unknown parameter {key!r}{hint}; allowed: {', '.join(known)}")
    try:
        return with_overrides(spec, {"params": change.params, "options": change.options})
    except ValidationError as error:
        raise WhatIfError(_messages(error)) from None


def _messages(error: ValidationError) -> str:
    parts = []
    for item in error.errors():
        where = ".".join(str(p) for p in item["loc"])
        message = str(item["msg"]).removeprefix("Value error, ")
        parts.append(f"{where}: {message}" if where else message)
    return "; ".join(parts)


def changed_agent(service: ServiceState, state: State, change: Change) -> AgentLike:
    """A new agent in `state` with `change` applied (the run is not touched)."""
    spec = changed_spec(state.spec, change)
    agent = recording(service.runner.recorder.agents.restore(spec, _copied(state.snapshot)))
    goals = {str(g["name"]) for g in agent.goals()}
    for name, value in change.motivations.items():
        if name not in goals:
            close = difflib.get_close_matches(name, sorted(goals), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise WhatIfError(
                f"unknown goal {name!r}{hint}; goals at tick {state.tick}: "
                + ", ".join(sorted(goals))
            )
        if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 <= value <= 1):
            raise WhatIfError(f"motivation of {name!r} must be a number from 0 to 1")
        try:
            agent.set_motivation(name, float(value))
        except (KeyError, ValueError) as error:
            raise WhatIfError(f"motivation of {name!r}: {error}") from None
    return agent


def decide(service: ServiceState, state: State, change: Change) -> dict[str, Any]:
    """The tick of `state` decided on a changed copy, in the shape of GET /api/ticks."""
    agent = changed_agent(service, state, change)
    outcome = _tick(agent)
    captured = capture(agent, outcome)
    if captured is None:
        raise NotRebuildableError("the run's agent makes no decision records")
    return {**live_view(state.tick, captured), "change": change.as_dict(), "run": state.run_id}


def _tick(agent: AgentLike) -> Any:
    """The copy's tick; an error in it comes from the change (the run made this tick)."""
    try:
        return agent.tick()
    except (ValueError, TypeError, KeyError, ArithmeticError) as error:
        raise WhatIfError(f"the changed agent cannot make the tick: {error}") from None


def winner(service: ServiceState, state: State, change: Change) -> str | None:
    agent = changed_agent(service, state, change)
    selected = _tick(agent).as_dict().get("selected")
    return None if selected is None else str(selected)


def needed_motivation(
    service: ServiceState, state: State, goal: str, behaviour: str, change: Change
) -> dict[str, Any]:
    """The smallest motivation of `goal` in [0, 1] at which `behaviour` is selected
    (module docstring: scan, then bisection)."""

    def wins(value: float) -> str | None:
        motivations = {**change.motivations, goal: value}
        return winner(service, state, Change(motivations, change.params, change.options))

    names = {
        b["name"]
        for b in service.runner.recorder.agents.restore(
            state.spec, _copied(state.snapshot)
        ).behaviours()
    }
    if behaviour not in names:
        close = difflib.get_close_matches(behaviour, sorted(names), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise WhatIfError(f"unknown behaviour {behaviour!r}{hint}")
    scan = [i / (SCAN_POINTS - 1) for i in range(SCAN_POINTS)]
    seen: list[dict[str, Any]] = []
    first: int | None = None
    for i, value in enumerate(scan):
        selected = wins(value)
        seen.append({"motivation": value, "selected": selected})
        if selected == behaviour:
            first = i
            break
    evaluations = len(seen)
    if first is None:
        return {
            "goal": goal,
            "behaviour": behaviour,
            "tick": state.tick,
            "answer": "never",
            "motivation": None,
            "method": _method(),
            "evaluations": evaluations,
            "scan": seen,
        }
    high = scan[first]
    low = scan[first - 1] if first > 0 else None
    if low is not None:
        while high - low > TOLERANCE:
            middle = (low + high) / 2
            evaluations += 1
            if wins(middle) == behaviour:
                high = middle
            else:
                low = middle
    return {
        "goal": goal,
        "behaviour": behaviour,
        "tick": state.tick,
        "answer": high,
        "motivation": high,
        "method": _method(),
        "evaluations": evaluations,
        "scan": seen,
    }


def _copied(snapshot: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of a snapshot (JSON data; faster than `copy.deepcopy`)."""
    copied: dict[str, Any] = json.loads(json.dumps(snapshot))
    return copied


def _method() -> str:
    return (
        f"scan of {SCAN_POINTS} evenly spaced motivations in [0, 1], then bisection to "
        f"{TOLERANCE} between the first winning value and the one before it"
    )


def fork_run(service: ServiceState, state: State, change: Change) -> Adopted:
    """A new run from `state` with `change` (module docstring); not yet adopted."""
    recorder = service.runner.recorder
    agent = changed_agent(service, state, change)
    spec = changed_spec(state.spec, change)
    overrides = {**(state.overrides or {})}
    overrides["params"] = {**overrides.get("params", {}), **change.params}
    overrides["options"] = {**overrides.get("options", {}), **change.options}
    overrides["motivations"] = dict(change.motivations)
    with service.sessions() as session:
        origin = repository.get_run(session, run_id=state.run_id)
        if origin is None:
            raise NotRebuildableError(f"no run {state.run_id}")
        scenario, seed, approval = origin.scenario, origin.seed, origin.require_approval
    return recorder.fork_run(
        scenario=scenario,
        seed=seed,
        require_approval=approval,
        spec=spec,
        agent=agent,
        tick=state.tick - 1,
        origin_run_id=state.run_id,
        origin_tick=state.tick,
        overrides=overrides,
    )


__all__ = [
    "Change",
    "NotRebuildableError",
    "State",
    "WhatIfError",
    "decide",
    "fork_run",
    "needed_motivation",
    "run_spec",
    "state_of",
]
