"""Dead-end avoidance: the robot does not take a step that leaves a goal unreachable.

An ordering trap (issue 7: the milk picked up first with one hand and no way to put it
down) is a step after which a goal that could still be achieved can no longer be, with
every behaviour the robot knows. The network cannot see it: spreading activation knows
that Add Milk feeds the goal, not that the full hand will be needed first. The guard asks
the symbolic model of the known behaviours (`app.agent.symbolic`, never the true map):

    veto(B)  iff  ∃ G taking part:  reach(S, G)  ∧  ¬reach(S ⊕ B, G)
                  and no goal B serves that stays reachable after B is wanted more than G

where S is the current state (or, for a behaviour that lacks only being next to a found
object, the state after walking there), S ⊕ B the state after B's step, and reach a
search over the known behaviours plus the walk and pick-up that an object never seen
usually teaches on its own tag (`SymbolicModel(imagine=...)`, optimistic about what the
robot cannot know yet). A vetoed behaviour leaves the network for this tick, so it
neither runs nor draws energy to the walk towards it (forbidding it alone left the robot
walking back and forth between the seedling it may not pick up and the pot). Walks are
never vetoed (the robot can always walk back) and neither is a step the model does not
know how to apply. A goal that some behaviour serves through an action the model does not
represent is never protected (the model could be wrong about it), and a search that runs
out of budget protects nothing: the guard only vetoes what it has proved. Option
`avoid_traps` (default on; the `-thesis` scenarios turn it off).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from app.agent.symbolic import DEFAULT_NODE_BUDGET, Keys, SymbolicModel

GUARDED_KINDS = frozenset({"pick_up", "use", "put_down", "wait"})
"""Step kinds the guard checks; a `go_to` is reversible, `explore` is not a step."""
MODELLED_KINDS = frozenset({"go_to", "pick_up", "use", "put_down", "wait", "explore"})
"""Action types the symbolic model represents (others make a goal unprotected)."""


@dataclass(frozen=True)
class Veto:
    """A behaviour kept from running this tick, and the goals it would strand."""

    behaviour: str
    goals: tuple[str, ...]
    why: str | None = None
    """A reason other than a dead end (a suspended behaviour's, `app.agent.progress`)."""

    @property
    def reason(self) -> str:
        if self.why is not None:
            return self.why
        return f"would leave {', '.join(self.goals)} unreachable with the known behaviours"

    def as_dict(self) -> dict[str, object]:
        return {"behaviour": self.behaviour, "goals": list(self.goals), "reason": self.reason}


@dataclass
class TrapGuard:
    """The veto rule of the module docstring, with its searches cached on the state and
    what the robot knows (a walk under way changes neither, so it costs no search)."""

    budget: int = DEFAULT_NODE_BUDGET
    cache: dict[tuple[object, ...], bool | None] = field(default_factory=dict)
    searches: int = 0

    def reach(
        self, model: SymbolicModel, state: Keys, condition: str, signature: object
    ) -> bool | None:
        key = (state, condition, signature, tuple(model.learnable))
        if key not in self.cache:
            if len(self.cache) > 1024:
                self.cache.clear()
            self.searches += 1
            self.cache[key] = model.reachable(state, [condition], budget=self.budget)
        return self.cache[key]

    def vetoes(
        self,
        model: SymbolicModel,
        state: Keys,
        candidates: Iterable[str],
        goals: Sequence[tuple[str, str, float]],
        *,
        serves: Mapping[str, frozenset[str]],
        unmodelled: frozenset[str],
        signature: object,
    ) -> list[Veto]:
        """The vetoes among `candidates` (behaviours of the network); `goals` are (name,
        condition, motivation) of the goals taking part, `serves` behaviour → goals it
        serves, `unmodelled` the goals served through an action the model lacks. A
        proposition true in `state` is not learnable (`SymbolicModel.settle`): the robot
        has seen it, so a step deleting it that nothing known restores is a real loss."""
        model.settle(state)
        protected = [
            g
            for g in goals
            if g[2] > 0
            and g[0] not in unmodelled
            and self.reach(model, state, g[1], signature) is True
        ]
        if not protected:
            return []
        out: list[Veto] = []
        for name in candidates:
            step = model.step(name)
            if step is None or step.kind not in GUARDED_KINDS:
                continue
            before = model.approach(step, state)
            after = model.apply(step, before) if before is not None else None
            if after is None:
                continue
            stranded = [g for g in protected if self.reach(model, after, g[1], signature) is False]
            if not stranded:
                continue
            served = serves.get(name, frozenset())
            kept = [
                g[2]
                for g in goals
                if g[0] in served
                and g not in stranded
                and self.reach(model, after, g[1], signature) is not False
            ]
            if kept and max(kept) > max(g[2] for g in stranded):
                continue
            out.append(Veto(name, tuple(g[0] for g in stranded)))
        return out
