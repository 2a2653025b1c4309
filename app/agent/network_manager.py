"""The behaviour network manager (§3.4, §3.5): known goals and behaviours, and their life cycle.

It keeps the robot's on-board store of goals and behaviours (the robot's own ones and
those learned from tags) and, each tick, says which of them make up the network:

- a goal takes part when it is `active` with motivation > 0. Goals learned from a tag
  start as `new`; with `require_approval` they wait for a person's approval (§3.4,
  figure 3-6), otherwise they become active at once;
- a goal whose motivation is set to 0, or that is cancelled, leaves the network together
  with every behaviour that serves no other goal taking part (§3.5); giving it motivation
  again brings both back;
- a goal whose condition becomes true is `completed`; restarting it makes it active again
  (the agent also restores its object's initial propositions, §5.1.3). A completed goal
  takes its behaviours out too (an extension of §3.5's rule: otherwise `Bake`, still
  executable after the cake is baked and fed by its true preconditions, keeps pulling the
  robot back to the kitchen); restarting the goal brings them back.

Which goals a behaviour *serves* is decided from the lists alone, whatever the state:
B serves G when G's condition is in add(B), or B adds a precondition of a behaviour that
serves G (the static closure of figure 4-4's goal annotation). A behaviour takes part in
the network only while it serves at least one goal that takes part: behaviours learned
before any goal needs them wait in the store ("it cannot utilise those behaviours until
a goal is added", §5.1.1). Without this rule the energy of true preconditions alone can
make the robot pick up an ingredient it has no use for yet and block its one hand.

Extension (`options.completion_bonus` = λ ≥ 0, off by default; thesis §6.5.2 and §7.3
item 4, "prioritising goals close to completion"): the network sees a goal's motivation
as m' = m · (1 + λ · p), where p ∈ [0, 1] is the goal's progress, the largest fraction of
true preconditions among the behaviours that achieve it directly.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from app.engine.model import Behaviour, Goal, WorldState, normalise
from app.engine.vocabulary import GoalStatus


class GoalChangeKind(StrEnum):
    """What happened to a goal (the `goal` events of the GUI)."""

    DISCOVERED = "discovered"
    """Learned from a tag."""
    APPROVED = "approved"
    """A person accepted a new goal."""
    CHANGED = "changed"
    """Its motivation was changed."""
    COMPLETED = "completed"
    """Its condition became true."""
    CANCELLED = "cancelled"
    """A person withdrew it."""
    RESTARTED = "restarted"
    """Made active again, its object's initial propositions restored; or a failed goal
    retried (detail `retry` says why)."""
    FAILED = "failed"
    """It made no progress while tried (detail `reason`, table 3-1)."""


@dataclass
class GoalRecord:
    """A known goal with its life-cycle data."""

    name: str
    condition: str
    motivation: float
    status: GoalStatus
    source: str | None = None
    """The object whose tag taught it; None for the robot's own goals."""
    initial_motivation: float = 1.0
    reason: str | None = None
    """Why it failed (None unless `failed`)."""
    version: int = 1
    """+1 on every change (the API's ETag / If-Match)."""

    @property
    def takes_part(self) -> bool:
        return self.status is GoalStatus.ACTIVE and self.motivation > 0

    def info(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "condition": self.condition,
            "motivation": self.motivation,
            "status": self.status.value,
            "source": self.source,
            "reason": self.reason,
            "version": self.version,
        }

    def to_data(self) -> dict[str, Any]:
        return {**self.info(), "initial_motivation": self.initial_motivation}

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> GoalRecord:
        return cls(
            name=data["name"],
            condition=data["condition"],
            motivation=float(data["motivation"]),
            status=GoalStatus(data["status"]),
            source=data["source"],
            initial_motivation=float(data["initial_motivation"]),
            reason=data.get("reason"),
            version=int(data.get("version", 1)),
        )


@dataclass(frozen=True)
class GoalChange:
    """One change to a goal, as reported in a tick result."""

    goal: str
    change: GoalChangeKind
    status: GoalStatus
    motivation: float
    source: str | None = None
    detail: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "goal": self.goal,
            "change": self.change.value,
            "status": self.status.value,
            "motivation": self.motivation,
            "source": self.source,
            **dict(self.detail),
        }


@dataclass(frozen=True)
class BehaviourRecord:
    behaviour: Behaviour
    source: str | None = None
    """The object whose tag taught it; None for the robot's own behaviours."""


def check_motivation(value: float) -> float:
    """A motivation must be a finite number from 0 to 1 (ValueError otherwise)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"motivation must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or not 0.0 <= value <= 1.0:
        raise ValueError(f"motivation must be a finite number from 0 to 1, got {value}")
    return value


CANCELLABLE = frozenset({GoalStatus.NEW, GoalStatus.ACTIVE})
RESTARTABLE = frozenset({GoalStatus.COMPLETED, GoalStatus.FAILED, GoalStatus.CANCELLED})


class BehaviourNetworkManager:
    """The robot's known goals and behaviours, and which of them form the network now."""

    def __init__(self, *, require_approval: bool = False, completion_bonus: float = 0.0) -> None:
        self.require_approval = require_approval
        self.completion_bonus = completion_bonus
        self.goals: dict[str, GoalRecord] = {}
        self.behaviours: dict[str, BehaviourRecord] = {}
        self._serves: dict[str, frozenset[str]] | None = None

    # --- learning ----------------------------------------------------------------------

    def add_goal(
        self,
        name: str,
        condition: str | None,
        motivation: float,
        *,
        source: str | None,
        initial: bool = False,
    ) -> GoalChange | None:
        """Learn a goal (None if a goal of that name is known already).

        The robot's own goals (`initial`) start active; learned ones start new and become
        active at once unless approval is required.
        """
        if name in self.goals:
            return None
        status = GoalStatus.ACTIVE if initial or not self.require_approval else GoalStatus.NEW
        record = GoalRecord(
            name=name,
            condition=condition or name,
            motivation=motivation,
            status=status,
            source=source,
            initial_motivation=motivation,
        )
        self.goals[name] = record
        self._serves = None
        if initial:
            return None
        return self._change(record, GoalChangeKind.DISCOVERED)

    def add_behaviour(self, behaviour: Behaviour, source: str | None) -> bool:
        """Learn a behaviour; False if one of that name is known already (the first is kept)."""
        if behaviour.name in self.behaviours:
            return False
        self.behaviours[behaviour.name] = BehaviourRecord(behaviour, source)
        self._serves = None
        return True

    def withdraw_behaviours(self, source: str) -> list[str]:
        """Forget every behaviour a tag taught (a newer version of it replaces them)."""
        gone = [name for name, r in self.behaviours.items() if r.source == source]
        for name in gone:
            del self.behaviours[name]
        if gone:
            self._serves = None
        return gone

    def remap(
        self,
        behaviour: Callable[[str, Behaviour], Behaviour],
        condition: Callable[[str, str], str],
    ) -> None:
        """Replace every behaviour and goal condition by its mapped form (the ontology's
        canonical one, `app.agent.ontology`); `behaviour(name, b)`, `condition(goal, c)`."""
        for name, record in self.behaviours.items():
            mapped = behaviour(name, record.behaviour)
            self.behaviours[name] = BehaviourRecord(mapped, record.source)
        for name, goal in self.goals.items():
            goal.condition = condition(name, goal.condition)
        self._serves = None

    # --- the network -------------------------------------------------------------------

    def serves(self) -> dict[str, frozenset[str]]:
        """Behaviour name → the goals it can help achieve (static closure over the lists)."""
        if self._serves is not None:
            return self._serves
        adders: dict[str, list[str]] = defaultdict(list)
        for name, record in self.behaviours.items():
            for key in record.behaviour.add_keys:
                adders[key].append(name)
        served: dict[str, set[str]] = defaultdict(set)
        for goal in self.goals.values():
            frontier = list(adders.get(normalise(goal.condition), ()))
            while frontier:
                name = frontier.pop()
                if goal.name in served[name]:
                    continue
                served[name].add(goal.name)
                for key in self.behaviours[name].behaviour.pre_keys:
                    frontier.extend(b for b in adders.get(key, ()) if b != name)
        self._serves = {name: frozenset(served.get(name, ())) for name in self.behaviours}
        return self._serves

    def in_network(self, behaviour: str) -> bool:
        """Whether the behaviour serves at least one goal that takes part (§3.4, §3.5)."""
        served = self.serves().get(behaviour, frozenset())
        return any(self.goals[g].takes_part for g in served)

    def network_behaviours(self) -> list[Behaviour]:
        return [r.behaviour for name, r in self.behaviours.items() if self.in_network(name)]

    def network_goals(self, state: WorldState, scale: float = 1.0) -> list[Goal]:
        """The goals taking part, with the motivation the network sees (scaled, and raised
        for progress when `completion_bonus` is on)."""
        out = []
        for record in self.goals.values():
            if not record.takes_part:
                continue
            motivation = record.motivation * scale
            if self.completion_bonus > 0:
                motivation *= 1.0 + self.completion_bonus * self.progress(record, state)
            out.append(Goal(record.name, record.condition, motivation, GoalStatus.ACTIVE))
        return out

    def relevance_weights(self) -> dict[str, float]:
        """w(B) = max{m(G) : G served by B, taking part} / max{m(G) : G taking part}.

        The agent's `relevance` extension: how much a behaviour's true preconditions count,
        relative to the behaviours of the most wanted goal (see `app.agent.agent`).
        """
        taking = {n: g.motivation for n, g in self.goals.items() if g.takes_part}
        top = max(taking.values(), default=0.0)
        if top <= 0:
            return {}
        serves = self.serves()
        weights: dict[str, float] = {}
        for name in self.behaviours:
            wanted = [taking[g] for g in serves.get(name, ()) if g in taking]
            if wanted:
                weights[name] = max(wanted) / top
        return weights

    def progress(self, goal: GoalRecord, state: WorldState) -> float:
        """p(G) = max over behaviours B with G's condition in add(B) of the fraction of B's
        precondition entries that hold in S (|pre(B) ∩ S| / |pre(B)| without OR entries)."""
        key = normalise(goal.condition)
        best = 0.0
        for name, record in self.behaviours.items():
            b = record.behaviour
            if key not in b.add_keys or not self.in_network(name):
                continue
            if not b.pre_entries:
                return 1.0
            held = sum(1 for entry in b.pre_entries if not entry.isdisjoint(state.keys))
            best = max(best, held / len(b.pre_entries))
        return best

    def signature(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """What the network is made of, to tell when its structure changed."""
        behaviours = tuple(n for n in self.behaviours if self.in_network(n))
        goals = tuple(n for n, g in self.goals.items() if g.takes_part)
        return behaviours, goals

    # --- life cycle --------------------------------------------------------------------

    def goal(self, name: str) -> GoalRecord:
        try:
            return self.goals[name]
        except KeyError:
            raise KeyError(f"unknown goal {name!r}") from None

    def set_motivation(self, name: str, value: float) -> GoalChange:
        """Change a goal's motivation; a cancelled goal given motivation > 0 is active again."""
        record = self.goal(name)
        value = check_motivation(value)
        before = record.motivation
        record.motivation = value
        if value > 0 and record.status is GoalStatus.CANCELLED:
            record.status = GoalStatus.ACTIVE
        return self._change(record, GoalChangeKind.CHANGED, {"previous": before})

    def approve(self, name: str, motivation: float | None = None) -> GoalChange:
        """A new goal becomes active, with `motivation` when one is given."""
        record = self.goal(name)
        if record.status is not GoalStatus.NEW:
            raise ValueError(f"goal {name!r} is {record.status.value}, only new goals are approved")
        if motivation is not None:
            record.motivation = check_motivation(motivation)
        record.status = GoalStatus.ACTIVE
        return self._change(record, GoalChangeKind.APPROVED)

    def check_cancel(self, name: str) -> GoalRecord:
        """The goal, if it may be cancelled: only a new or active one (ValueError otherwise)."""
        record = self.goal(name)
        if record.status not in CANCELLABLE:
            raise ValueError(
                f"goal {name!r} is {record.status.value}, only new or active goals are cancelled"
            )
        return record

    def cancel(self, name: str) -> GoalChange:
        record = self.check_cancel(name)
        record.status = GoalStatus.CANCELLED
        return self._change(record, GoalChangeKind.CANCELLED)

    def check_restart(self, name: str) -> GoalRecord:
        """The goal, if it may be restarted: only a completed, failed or cancelled one."""
        record = self.goal(name)
        if record.status not in RESTARTABLE:
            raise ValueError(
                f"goal {name!r} is {record.status.value}, only completed, failed or "
                "cancelled goals are restarted"
            )
        return record

    def restart(self, name: str, detail: Mapping[str, Any] | None = None) -> GoalChange:
        """Active again; a goal without motivation gets its initial motivation back."""
        record = self.check_restart(name)
        record.status = GoalStatus.ACTIVE
        record.reason = None
        if record.motivation <= 0:
            record.motivation = record.initial_motivation
        return self._change(record, GoalChangeKind.RESTARTED, detail)

    def fail(self, name: str, reason: str) -> GoalChange:
        """An active goal that made no progress becomes failed, with the reason."""
        record = self.goal(name)
        record.status = GoalStatus.FAILED
        record.reason = reason
        return self._change(record, GoalChangeKind.FAILED, {"reason": reason})

    def retry(self, name: str, why: str) -> GoalChange:
        """A failed goal is active again (learned something for it, or its back-off ended)."""
        record = self.goal(name)
        record.status = GoalStatus.ACTIVE
        record.reason = None
        return self._change(record, GoalChangeKind.RESTARTED, {"retry": why})

    def complete_achieved(self, state: WorldState) -> list[GoalChange]:
        """Active goals whose condition is true become completed."""
        changes = []
        for record in self.goals.values():
            if record.status is GoalStatus.ACTIVE and normalise(record.condition) in state.keys:
                record.status = GoalStatus.COMPLETED
                changes.append(self._change(record, GoalChangeKind.COMPLETED))
        return changes

    def owned_propositions(self, source: str | None) -> list[str]:
        """Every proposition named by the goals and behaviours from one source."""
        out: list[str] = []
        for record in self.behaviours.values():
            if record.source == source:
                b = record.behaviour
                out += [*b.precondition_names, *b.add, *b.delete]
        out += [g.condition for g in self.goals.values() if g.source == source]
        return out

    def _change(
        self,
        record: GoalRecord,
        kind: GoalChangeKind,
        detail: Mapping[str, Any] | None = None,
    ) -> GoalChange:
        record.version += 1
        return GoalChange(
            goal=record.name,
            change=kind,
            status=record.status,
            motivation=record.motivation,
            source=record.source,
            detail=dict(detail or {}),
        )

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        return {
            "goals": [g.to_data() for g in self.goals.values()],
            "behaviours": [behaviour_data(r.behaviour, r.source) for r in self.behaviours.values()],
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        self.goals = {g["name"]: GoalRecord.from_data(g) for g in data["goals"]}
        self.behaviours = {}
        for item in data["behaviours"]:
            self.behaviours[item["name"]] = BehaviourRecord(
                behaviour_from_data(item), item.get("source")
            )
        self._serves = None


def behaviour_data(behaviour: Behaviour, source: str | None) -> dict[str, Any]:
    return {
        "name": behaviour.name,
        "preconditions": behaviour.precondition_data(),
        "add": list(behaviour.add),
        "delete": list(behaviour.delete),
        "action": dict(behaviour.action) if behaviour.action is not None else None,
        "source": source,
    }


def behaviour_from_data(data: Mapping[str, Any]) -> Behaviour:
    return Behaviour(
        name=data["name"],
        preconditions=tuple(data.get("preconditions", ())),
        add=tuple(data.get("add", ())),
        delete=tuple(data.get("delete", ())),
        action=dict(data["action"]) if data.get("action") is not None else None,
    )
