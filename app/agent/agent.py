"""The agent: one tick of the dynamic behaviour network in the grid world (figures 3-1, 3-2).

`Agent.tick()` runs, in this order:

1. **sense**: the simulator's state after the previous tick (the robot sensed the cells
   around it when it moved);
2. **read tags** of the objects in range (`WirelessTagManager`); accepted tags teach goals,
   behaviours and their object's initial internal propositions, rejected ones are
   recorded with their reason and the object is treated as tag-less (table 3-1);
3. **scripted user actions** due now (scenario key `script`, §5.1.3);
4. **update goals**: goals whose condition is already true are completed;
5. **build the network** from the active goals and the behaviours in the network
   (`BehaviourNetworkManager`) and the world state (`EnvironmentManager`), §3.4;
6. **decide** (`BehaviourNetwork.decide`, activation carried over from the last tick);
7. **act**: the selected behaviour's action is carried out by the simulator and, if it
   succeeded, its add and delete lists change the internal propositions. A failing action
   is logged and survived (table 3-1, "failed behaviour"): nothing but time changes;
8. **record**: goals achieved now are completed, and a frozen `TickResult` is returned
   and handed to every hook in `agent.hooks` (persistence and streaming subscribe there;
   the agent itself does no I/O).

`TickResult.state` is the world state the decision was made in; `position` and `path`
are the robot's after the action.

Options the agent reads from the scenario's `options` (the rest go to the engine):
- `commitment` κ (engine option, see `app.engine.selection`): which behaviours are
  committed is decided here, after the thesis' proposal in §4.3.3.4 ("if the agent
  performs a 'Go To' object behaviour then on the next time step additional motivation
  would be added to the same 'Go To' behaviour until the agent is able to navigate to the
  object"), generalised to the intention it serves:
  C(t) = {b(t−1)} while b(t−1)'s multi-step action is under way: a go to until the robot
  is next to the target (it moved and its planned path is not finished); an explore until
  a new object comes into view or nothing is left to explore ("the robot will explore its
  environment until the wireless tag manager is able to find a wireless tag", §3.4);
  otherwise, after a successful b(t−1),
  C(t) = {x executable now, not executable at t−1, pre(x) ∩ add(b(t−1)) ≠ ∅}: the
  behaviours that b(t−1) has just enabled (arriving next to the flour enables
  `Pick up Flour`, holding it enables `Add Flour`), except one that reverses b(t−1)
  (`app.agent.commitment.undoes`: `Put down Flour` right after `Pick up Flour`, or the
  other way round).
  κ = 0 (the thesis) switches it off;
- `relevance` (default false; an extension after §6.5.2 and §7.3 item 2, "utilizing the
  relevance of observations"): a goal's motivation also scales the environment input of
  the behaviours serving it, w(B) = max{m(G) : G served by B, taking part} / max{m(G) :
  G taking part}, passed to the engine as `options.environment_weights`. Without it a
  true precondition feeds a behaviour the same energy however little its goal is wanted,
  so lowering a goal's motivation hardly changes what the robot does (§5.1.3);
- `graded` (default false; graded observations, §6.5.2, §7.3 item 2, after Dorer's
  extended behaviour networks): the decision state carries the degree of `Near X` for
  every remembered object X, d = 1 − w/D (`app.agent.environment`, (G-1)), which scales
  the environment input `Near X` gives, so the behaviours of nearer objects get more;
- `completion_bonus` λ (`app.agent.network_manager`);
- `motivation_scale` s (default 1): the network sees a goal's motivation as s·m, so people
  keep setting motivations from 0 to 1 (figure 3-6's percentages) while a scenario
  keeps the goal strength its parameters were fitted with (γ·s·m per goal link);
- `planning` w (default 0, the pure network): the hybrid look-ahead of
  `app.agent.lookahead` adds w·γ·m'·2^(−k) to the k-th behaviour of each goal's plan;
- `retry_planning` w_r (default 1; 0 off): a goal retried after it failed (table 3-1,
  `app.agent.progress`) gets the same look-ahead with weight w_r while `planning` is 0,
  so the network's first try stays the pure network and a goal it could not reach alone
  is tried again along the known behaviours' plan (the books put down to free the hand);
- `avoid_traps` (default true; the `-thesis` scenarios set it false): dead-end avoidance
  (`app.agent.traps`): an executable behaviour whose step would leave a goal taking part
  unreachable with the known behaviours is not selected this tick (tick key `avoided`);
- `subnetwork_activation` (`keep`, `reset`): hierarchical networks (`app.agent.hierarchy`):
  a selected high-level behaviour runs its own sub-network, whose low-level selection is
  what acts; the top-level intention stays on the high-level behaviour while it is under
  way (until its sub-goals hold);
- `stuck_window` W (default from the map, `app.agent.progress.stuck_window`) and
  `failure_window` F (default W; 0: goals never fail): progress, failed goals and their
  retry (`app.agent.progress`). After the action, every goal's progress is judged; goals
  that fail leave the network, failed goals that are retried come back (goal changes
  `failed` and `restarted` with `retry`).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import random
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from app.agent.breakpoints import MAX_NAME, SPEC_ADAPTER
from app.agent.commitment import Intention as _Intention
from app.agent.commitment import committed_behaviours, under_way
from app.agent.control import Control
from app.agent.environment import EnvironmentManager
from app.agent.hierarchy import (
    Descent,
    Hierarchy,
    LevelRecord,
    SubNetwork,
    fallback,
    path_name,
    with_fallback,
)
from app.agent.lookahead import GoalPlan, Lookahead, add_bonus
from app.agent.network_manager import (
    BehaviourNetworkManager,
    GoalChange,
    GoalChangeKind,
    behaviour_data,
    behaviour_from_data,
)
from app.agent.ontology import Ontology, known_terms
from app.agent.progress import (
    ACTION_RETRIES,
    GoalView,
    ProgressTracker,
    Verdict,
    longest_path_estimate,
    stuck_window,
)
from app.agent.symbolic import FIND, Keys, SymbolicModel
from app.agent.tags import Clock, TagRejection, WirelessTagManager, parse_time, source_words
from app.agent.traps import GUARDED_KINDS, MODELLED_KINDS, TrapGuard, Veto
from app.agent.world_spec import WorldSpec
from app.engine import kernels
from app.engine.links import build_links
from app.engine.model import Behaviour, Goal, Link, WorldState, normalise
from app.engine.network import BehaviourNetwork, Decision
from app.engine.options import Backend
from app.engine.spreading import MAES_FAMILY
from app.engine.vocabulary import GoalStatus
from app.scenarios.build import behaviour_from_spec
from app.scenarios.schema import ScenarioSpec
from app.sim.grid import Cell, bfs_distances, neighbours4
from app.sim.perception import HAND_EMPTY, HAND_FULL, UNEXPLORED, found, have, near
from app.sim.world import Action, ActionType, GridWorld, State, StepResult

log = logging.getLogger(__name__)

AGENT_OPTIONS = frozenset(
    {
        "completion_bonus",
        "motivation_scale",
        "relevance",
        "graded",
        "planning",
        "retry_planning",
        "avoid_traps",
        "stuck_window",
        "failure_window",
        "ontology",
        "start_time",
        "seconds_per_tick",
        "subnetwork_activation",
    }
)
"""Scenario options read by the agent and not passed to the engine."""
SNAPSHOT_VERSION = 1
READS_AGAIN = 3
"""How many unreadable contents of one tag send the robot back to read it again
(`World.read_again`); a tag that never reads is then left, its rejection shown."""
RETRY_LIMIT = 3
"""Failed actions in a row after which the commitment to the failing intention ends."""


def counts_for_objective(condition: str) -> bool:
    """Whether a goal with this condition is part of the default objective (world key
    `objective` unset): every goal that is not about exploring."""
    return condition.casefold() != "explored"


def _behaviour_name(name: str) -> str:
    if not isinstance(name, str) or not 0 < len(name) <= MAX_NAME:
        raise ValueError(f"a behaviour name must be text of 1 to {MAX_NAME} characters")
    return name


class ScriptTrigger(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    goal: str
    change: GoalChangeKind = GoalChangeKind.DISCOVERED


class ScriptEntry(BaseModel):
    """A timed user action (§5.1.3): at tick `tick`, or `delay` ticks after a goal event."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    tick: int | None = Field(None, ge=1)
    after: ScriptTrigger | None = None
    delay: int = Field(0, ge=0)
    action: Literal["set_motivation", "cancel", "restart", "approve", "write_tag"]
    goal: str | None = None
    value: float | None = None
    object: str | None = None
    """write_tag: the object whose tag a person rewrites (tag metadata, a newer version)."""
    tag: Any = None
    """write_tag: the new raw tag content (validated when the robot reads it)."""

    @model_validator(mode="after")
    def _when(self) -> ScriptEntry:
        if (self.tick is None) == (self.after is None):
            raise ValueError("a script entry needs exactly one of 'tick' and 'after'")
        if self.action == "set_motivation" and self.value is None:
            raise ValueError("set_motivation needs a 'value'")
        if self.action == "write_tag":
            if self.object is None or self.tag is None:
                raise ValueError("write_tag needs an 'object' and a 'tag'")
        elif self.goal is None:
            raise ValueError(f"{self.action} needs a 'goal'")
        return self


@dataclass(frozen=True)
class TickResult:
    """What happened in one tick (persisted and streamed by later layers)."""

    tick: int
    selected: str | None
    energies: dict[str, float]
    position: Cell
    path: tuple[Cell, ...]
    state: tuple[str, ...]
    """True propositions when the decision was made."""
    goal_changes: tuple[dict[str, Any], ...] = ()
    learned: dict[str, list[str]] = field(default_factory=lambda: {"goals": [], "behaviours": []})
    tags_read: tuple[str, ...] = ()
    tags_rejected: tuple[dict[str, str], ...] = ()
    network_changed: bool = False
    contributions: tuple[dict[str, object], ...] = ()
    action: dict[str, Any] | None = None
    action_ok: bool = True
    message: str = ""
    committed: tuple[str, ...] = ()
    executable: tuple[str, ...] = ()
    threshold: float = 0.0
    iterations: int = 0
    held: str | None = None
    faults: tuple[dict[str, str], ...] = ()
    """Faults injected this tick (`app.sim.faults`): type and the behaviour or object."""
    progressed: tuple[str, ...] = ()
    """Goals that progressed this tick (`app.agent.progress`; completed ones included)."""
    taking_part: tuple[str, ...] = ()
    """Goals taking part after this tick."""
    plan: tuple[str, ...] = ()
    """The look-ahead's (or the planner agent's) plan for the most wanted goal."""
    avoided: tuple[dict[str, Any], ...] = ()
    """Behaviours the dead-end guard kept from running (`app.agent.traps`): behaviour,
    goals they would strand, reason."""
    tags_replaced: tuple[dict[str, Any], ...] = ()
    """Tags that replaced an older version of the same maker's tag: object, maker,
    version, previous, withdrawn (the behaviours the older version had taught)."""
    subnetworks: tuple[LevelRecord, ...] = ()
    """The sub-networks that decided under a selected high-level behaviour, top down
    (`app.agent.hierarchy`)."""
    executed: str | None = None
    """The low-level behaviour whose action ran, when `selected` is high-level."""
    succeeded: tuple[str, ...] = ()
    """High-level behaviours that succeeded this tick (paths, deepest first)."""
    record: dict[str, Any] | None = None
    """With `Agent.record_decisions`: the decision record (`app.engine.record`, with its
    iterations) and the network it was made on, ``{"decision", "network"}``; not part of
    `as_dict`."""
    control: dict[str, Any] = field(default_factory=dict)
    """A person's control in this tick (`app.agent.control`): ``forced`` (the behaviour
    forced, or null), ``forced_selected``, ``forbidden`` (names), and ``left``, the
    forces and bans with the ticks left after this tick."""
    breakpoints: tuple[dict[str, Any], ...] = ()
    """The breakpoints this tick fired (`app.agent.breakpoints.Hit`)."""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready data."""
        return {
            "tick": self.tick,
            "selected": self.selected,
            "energies": dict(self.energies),
            "position": list(self.position),
            "path": [list(c) for c in self.path],
            "state": list(self.state),
            "goal_changes": [dict(c) for c in self.goal_changes],
            "learned": {k: list(v) for k, v in self.learned.items()},
            "tags_read": list(self.tags_read),
            "tags_rejected": [dict(r) for r in self.tags_rejected],
            "network_changed": self.network_changed,
            "contributions": [dict(c) for c in self.contributions],
            "action": dict(self.action) if self.action is not None else None,
            "action_ok": self.action_ok,
            "message": self.message,
            "committed": list(self.committed),
            "executable": list(self.executable),
            "threshold": self.threshold,
            "iterations": self.iterations,
            "held": self.held,
            "faults": [dict(f) for f in self.faults],
            "progressed": list(self.progressed),
            "taking_part": list(self.taking_part),
            "plan": list(self.plan),
            "avoided": [dict(v) for v in self.avoided],
            "tags_replaced": [dict(r) for r in self.tags_replaced],
            "control": dict(self.control),
            "breakpoints": [dict(b) for b in self.breakpoints],
            **self._hierarchy_dict(),
        }

    def _hierarchy_dict(self) -> dict[str, Any]:
        """`subnetworks`, `executed`, `succeeded`: only in ticks where a sub-network ran,
        so runs without hierarchy keep their records byte for byte."""
        if not self.subnetworks and not self.succeeded:
            return {}
        return {
            "subnetworks": [level.as_dict() for level in self.subnetworks],
            "executed": self.executed,
            "succeeded": list(self.succeeded),
        }


@dataclass(frozen=True)
class Choice:
    """A selection made outside the behaviour network (a learned policy, `app.gym`):
    `behaviour` runs instead of the network's choice; None makes the robot wait."""

    behaviour: str | None


@dataclass
class _TickStart:
    """The first half of a tick (`Agent.prepare`): what was read and the decision state."""

    now: int
    changes: list[dict[str, Any]]
    learned_goals: list[str]
    learned_behaviours: list[str]
    read: list[str]
    rejected: list[TagRejection]
    state: WorldState
    replaced: list[dict[str, Any]] = field(default_factory=list)


class Agent:
    """The robot: simulator, the three managers of figure 3-2 and the behaviour network."""

    def __init__(
        self, spec: ScenarioSpec, *, seed: int, require_approval: bool | None = None
    ) -> None:
        if spec.world is None:
            raise ValueError(f"scenario {spec.name!r} has no world: it is not a grid scenario")
        self.spec = spec
        self.seed = seed
        self.world_spec = WorldSpec.model_validate(spec.world)
        self.require_approval = (
            self.world_spec.require_approval if require_approval is None else require_approval
        )
        self.script = [ScriptEntry.model_validate(item) for item in spec.script]
        options = spec.options.as_dict()
        self.motivation_scale = float(options.get("motivation_scale", 1.0))
        self.engine_options = {k: v for k, v in options.items() if k not in AGENT_OPTIONS}
        self.commitment = float(options.get("commitment", 0.0) or 0.0)
        self.relevance = bool(options.get("relevance", False))
        self.graded = bool(options.get("graded", False))
        self.params = spec.params.to_parameters()
        self.sim = GridWorld(self.world_spec.to_config(), faults=spec.faults.to_rates())
        self.sim.reset(seed)
        self.tags = WirelessTagManager(self.world_spec.max_tag_bytes)
        self.env = EnvironmentManager([o.name for o in self.sim.config.objects], spec.state)
        self.manager = BehaviourNetworkManager(
            require_approval=self.require_approval,
            completion_bonus=float(options.get("completion_bonus", 0.0) or 0.0),
        )
        self.use_ontology = bool(options.get("ontology", True))
        self.ontology = Ontology()
        """The run's merged ontology (`app.agent.ontology`): the scenario's, then tags'."""
        self.taught: dict[str, Behaviour] = {}
        """Behaviour name → the behaviour as taught (the manager holds its canonical form)."""
        self.taught_conditions: dict[str, str] = {}
        """Goal name → its condition as taught."""
        self.written_tags: dict[str, Any] = {}
        """Object id → tag content a person wrote on it (script action `write_tag`)."""
        self.read_raw: dict[str, Any] = {}
        """Object id → the content last read from its tag (before injected faults): what
        `tag_raw` shows, also after the tag was rewritten in the same tick."""
        start = options.get("start_time")
        self.clock = Clock(
            parse_time(str(start)) if start is not None else Clock.start,
            float(options.get("seconds_per_tick", 1.0)),
        )
        if spec.ontology is not None and self.use_ontology:
            self.ontology.merge(spec.ontology, source=None)
            self.env.set_ontology(self.ontology)
        for goal in spec.goals:
            self._learn_goal(goal.name, goal.condition, goal.motivation, None, initial=True)
        self.hierarchy = Hierarchy(
            strategy=str(spec.strategy),
            params=self.params,
            options=self.engine_options,
            motivation_scale=self.motivation_scale,
            commitment=self.commitment,
            relevance=self.relevance,
            activation=options.get("subnetwork_activation", "keep"),
        )
        for b in spec.behaviours:
            behaviour = behaviour_from_spec(b)
            if self._learn_behaviour(behaviour, None) and b.network is not None:
                self.hierarchy.add(behaviour, SubNetwork.from_entry(b.network))
        self.rng = random.Random(f"dbn-engine-{seed}")
        self.activation: dict[str, float] = {}
        self.energies: dict[str, float] = {}
        self.tick_count = 0
        self.intention = _Intention()
        self.used_by: dict[str, str] = {}
        """Object id → the behaviour that used it up (restart puts it back)."""
        self.event_ticks: dict[str, int] = {}
        """'goal:change' → the tick it first happened (script triggers)."""
        self.script_done: set[int] = set()
        self.pending: list[dict[str, Any]] = []
        """Goal changes made between ticks (by a person), reported with the next tick."""
        self.signature: tuple[tuple[str, ...], tuple[str, ...]] | None = None
        self.failures = 0
        self.retries = 0
        """Failed actions in a row the intention has survived (`_remember`)."""
        self.hooks: list[Callable[[TickResult], None]] = []
        self._started: _TickStart | None = None
        self.object_names = {o.id: o.name for o in self.sim.config.objects}
        self.planning = float(options.get("planning", 0.0) or 0.0)
        window = options.get("stuck_window")
        self.window = int(window) if window else stuck_window(self.sim.grid, self.sim.config.robot)
        failure = options.get("failure_window")
        self.progress = ProgressTracker(
            self.window, failure_window=None if failure is None else int(failure)
        )
        self.lookahead = Lookahead(self.planning)
        retry = options.get("retry_planning")
        self.retry_lookahead = Lookahead(1.0 if retry is None else float(retry))
        self.avoid_traps = bool(options.get("avoid_traps", True))
        self.guard = TrapGuard()
        self.avoided: list[Veto] = []
        self._guard_model: tuple[object, SymbolicModel, frozenset[str]] | None = None
        """The guard's model and the goals it cannot protect, for one state of knowledge."""
        self.unvetoed: list[Behaviour] = []
        """The network's behaviours this tick before the guard's vetoes took any out."""
        self.longest = longest_path_estimate(self.sim.grid, self.sim.config.robot)
        """D of graded observations (`environment`, (G-1))."""
        self.seen_objects: set[str] = set()
        """Ids of every object the robot has ever seen (or held)."""
        self.plans: list[GoalPlan] = []
        self.anchor: Cell | None = None
        self.record_decisions = False
        """Make every tick's `TickResult.record` (the service stores them; off for
        experiments, where it would only cost time)."""
        self.record_steps = False
        """With `record_decisions`: the record's ``decision`` also has its ``steps``, the
        iterations one by one (the service stores none; it recomputes them on request)."""
        self._structure: tuple[Any, dict[str, Any]] | None = None
        """The last decision's network structure (`decision_view`) and its key: reused
        while the network and its links stay the same."""
        self.control = Control()
        """Forced and forbidden behaviours and the breakpoints (`app.agent.control`)."""

    @classmethod
    def from_scenario(
        cls, spec: ScenarioSpec, *, seed: int, require_approval: bool | None = None
    ) -> Agent:
        """An agent at tick 0 of a grid scenario (object placement drawn from `seed`)."""
        return cls(spec, seed=seed, require_approval=require_approval)

    # --- the tick ----------------------------------------------------------------------

    def prepare(self) -> WorldState:
        """Run the first half of the next tick now, once: sense, read tags, scripted user
        actions, update goals. Returns the world state the tick's decision will be made in
        (with `manager.network_behaviours()`, what a policy outside the network chooses
        from, `app.gym`); the next `tick()` continues from here (take snapshots between
        ticks, not between the two halves)."""
        if self._started is None:
            self._started = self._begin()
        return self._started.state

    def _begin(self) -> _TickStart:
        self.tick_count += 1
        changes: list[dict[str, Any]] = self.pending
        self.pending = []
        sim = self.sim.state()
        replaced: list[dict[str, Any]] = []
        goals, behaviours, read, rejected = self._read_tags(sim, changes, replaced)
        self._run_script(self.tick_count, changes)
        state = self.env.world_state(sim)
        changes += self._record(self.manager.complete_achieved(state), "robot")
        return _TickStart(
            self.tick_count, changes, goals, behaviours, read, rejected, state, replaced
        )

    def tick(self, choice: Choice | None = None) -> TickResult:
        """Sense → read tags → update goals and behaviours → build → decide → act → record.

        With a `choice` (a policy outside the network, `app.gym`) the decision is that
        behaviour instead of the network's, and no energy is spread: it runs if it is in
        the network and executable in the decision state, else nothing runs (the robot
        waits) and the tick's message says why.
        """
        start = self._started if self._started is not None else self._begin()
        self._started = None
        now, changes, state = start.now, start.changes, start.state
        learned_goals, learned_behaviours = start.learned_goals, start.learned_behaviours
        read, rejected = start.read, start.rejected

        behaviours = self.manager.network_behaviours()
        goals = self.manager.network_goals(state, self.motivation_scale)
        forced = self.control.forced_behaviour  # a person's force wins over both
        suspended = self.progress.suspended_at(now)
        suspended.pop(forced or "", None)
        behaviours = [b for b in behaviours if b.name not in suspended]
        self.unvetoed = behaviours
        self.avoided = (
            self._traps(behaviours, goals, state) if self.avoid_traps and choice is None else []
        )
        self.avoided = [v for v in self.avoided if v.behaviour != forced]
        if self.avoided:
            out = {v.behaviour for v in self.avoided}
            behaviours = [b for b in behaviours if b.name not in out]
        self.avoided += [
            Veto(
                b, (), f"its action failed {ACTION_RETRIES} times in a row; left out until tick {t}"
            )
            for b, t in suspended.items()
        ]
        signature = self.manager.signature()
        network_changed = signature != self.signature
        self.signature = signature
        options = self.engine_options
        if self.relevance:
            options = {**options, "environment_weights": self.manager.relevance_weights()}
        network = BehaviourNetwork(
            behaviours,
            goals,
            strategy=self.spec.strategy,
            params=self.params,
            options=options,
        )
        names = {b.name for b in behaviours}
        network.activation = {k: v for k, v in self.activation.items() if k in names}
        network.rng = self.rng
        refused = ""
        forbidden = sorted(self.control.forbidden)
        if choice is None:
            committed = self._committed(behaviours, state)
            seen = self._graded(state) if self.graded else state
            decision = self._decide(network, behaviours, goals, seen, committed)
            self.activation = dict(network.activation)
            self.energies = dict(decision.energy_dict)
        else:
            decision, refused = self._chosen(choice, behaviours, state)
        if self.hierarchy.networks and decision.selected is not None:
            blocked = self.hierarchy.blocked((), decision.executable, state)
            order = [b.name for b in behaviours]
            decision = with_fallback(decision, fallback(decision, blocked, order))
        descent = self.hierarchy.descend(decision.selected, state, self.rng)

        result, action, message = self._act(self._runs(decision.selected, descent))
        failed = bool(message) or not result.ok
        message = message or refused
        self._see(result.state)
        succeeded = self.hierarchy.settle(descent, self.env, result.state) if descent else []
        after = self.env.world_state(result.state)
        completed = self.manager.complete_achieved(after)
        changes += self._record(completed, "robot")
        kept = self._remember(decision, result, action)
        if descent is not None:
            self.hierarchy.remember(
                descent,
                succeeded,
                ok=result.ok and action is not None,
                leaf_under_way=under_way(action, result),
                keep=kept,
            )
            if not kept and (decision.selected,) not in succeeded and self.intention.ok:
                self.intention.moving = True  # a high-level behaviour under way
        verdict = self._judge(
            after,
            decision.selected,
            failed and decision.selected is not None,
            message or result.message,
        )
        changes += self._apply_verdict(verdict)
        progressed = (*verdict.progressed, *(c.goal for c in completed))

        tick = TickResult(
            tick=now,
            selected=decision.selected,
            energies=dict(decision.energy_dict),
            position=result.state.robot,
            path=result.state.path,
            state=tuple(state.names()),
            goal_changes=tuple(changes),
            learned={"goals": learned_goals, "behaviours": learned_behaviours},
            tags_read=tuple(read),
            tags_rejected=tuple(r.as_dict() for r in rejected),
            network_changed=network_changed,
            contributions=tuple(c.as_dict() for c in decision.contributions),
            action=action.as_dict() if action is not None else None,
            action_ok=result.ok and not message,
            message=message or result.message,
            committed=decision.committed,
            executable=tuple(b.name for b in behaviours if b.name in decision.executable),
            threshold=decision.threshold,
            iterations=decision.iterations,
            held=result.state.hand,
            faults=tuple(self.sim.faults.collect()),
            progressed=progressed,
            taking_part=tuple(n for n, g in self.manager.goals.items() if g.takes_part),
            plan=next((p.plan.steps for p in self.plans if p.plan is not None), ()),
            avoided=tuple(v.as_dict() for v in self.avoided),
            tags_replaced=tuple(start.replaced),
            subnetworks=descent.levels if descent is not None else (),
            executed=descent.leaf.name if descent is not None and descent.leaf else None,
            succeeded=tuple(path_name(p) for p in succeeded),
            record=self._decision_view(network, decision) if decision.record is not None else None,
        )
        tick = self._controlled(tick, forced, forbidden)
        for hook in self.hooks:
            try:
                hook(tick)
            except Exception:  # a subscriber's failure must not stop the robot
                log.exception("tick hook failed")
        return tick

    def _decision_view(self, network: BehaviourNetwork, decision: Decision) -> dict[str, Any]:
        """`decision_view`, its network structure the same object as the last tick's while
        it is equal (most ticks: the links change when the state does, not every tick)."""
        links = tuple(decision.links)
        key = (
            tuple((g.name, g.motivation) for g in network.goals),
            tuple(b.name for b in network.behaviours),
            tuple((k.type, k.source, k.target, k.proposition, k.goals) for k in links),
        )
        last = self._structure
        structure = last[1] if last is not None and last[0] == key else None
        view = decision_view(
            network, decision, steps=self.record_steps, structure=structure, links=links
        )
        if structure is None:
            self._structure = (key, view["network"])
        return view

    def _decide(
        self,
        network: BehaviourNetwork,
        behaviours: list[Behaviour],
        goals: list[Goal],
        state: WorldState,
        committed: list[str],
    ) -> Decision:
        """The network's decision, with the look-ahead's bonus when `planning` > 0 (or,
        with `retry_planning`, for the goals retried after failing).

        With a plan, commitment keeps only the behaviours that are a plan's next step, and
        a walk under way: the plan is the intention (otherwise arriving next to the
        seedling commits the robot to picking it up, the very trap the plan avoids), but
        a walk is not broken off because the plan changed while the map grew (that made
        the robot turn back and forth on dbn-cake)."""
        self.plans = []
        lookahead, planned = self.lookahead, [g for g in goals if g.motivation > 0]
        if self.planning <= 0:  # the look-ahead only for the goals retried after failing
            lookahead = self.retry_lookahead
            retried = {n for n, p in self.progress.goals.items() if p.failures}
            planned = [g for g in planned if g.name in retried]
        if lookahead.weight > 0 and planned:
            model = self.model(self.unvetoed)  # a vetoed step may be a later step of a plan
            explorers = [b.name for b in behaviours if (b.action or {}).get("type") == "explore"]
            bonus, self.plans = lookahead.bonuses(
                model,
                state.keys,
                [(g.name, g.condition, g.motivation) for g in planned],
                gamma=self.params.gamma,
                explorers=explorers,
                signature=self.knowledge(),
            )
            network.activation = add_bonus(network.activation, bonus)
            firsts = {p.plan.steps[0] for p in self.plans if p.plan is not None and p.plan.steps}
            if firsts:
                nexts = {*(f for f in firsts if not f.startswith(FIND))}
                if any(f.startswith(FIND) for f in firsts):
                    nexts.update(explorers)
                walking = self.intention.behaviour if self.intention.moving else None
                committed = [c for c in committed if c in nexts or c == walking]
        control = self.control
        return network.decide(
            state,
            committed=committed,
            forbidden=control.forbidden,
            forced=control.forced_behaviour,
            record=self.record_decisions,
        )

    def _traps(
        self, behaviours: list[Behaviour], goals: list[Goal], state: WorldState
    ) -> list[Veto]:
        """The dead-end guard's vetoes among the network's behaviours whose step it checks
        (`app.agent.traps`)."""
        candidates = [
            b.name for b in behaviours if str((b.action or {}).get("type", "wait")) in GUARDED_KINDS
        ]
        if not candidates or not goals:
            return []
        serves = self.manager.serves()
        signature = (
            self.manager.signature(),
            frozenset(self.seen_objects),
            frozenset(self.tags.tags),
            frozenset(b.name for b in behaviours),
            frozenset(self.manager.behaviours),  # all known: what `serves` is built from
        )
        if self._guard_model is None or self._guard_model[0] != signature:
            untagged = [n for i, n in self.object_names.items() if i not in self.tags.tags]
            unmodelled = frozenset(
                goal
                for name, served in serves.items()
                if str((self.manager.behaviours[name].behaviour.action or {}).get("type", "wait"))
                not in MODELLED_KINDS
                for goal in served
            )
            model = self.model(behaviours, imagine=untagged)
            self._guard_model = (signature, model, unmodelled)
        _signature, model, unmodelled = self._guard_model
        return self.guard.vetoes(
            model,
            state.keys,
            candidates,
            [(g.name, g.condition, g.motivation) for g in goals],
            serves=serves,
            unmodelled=unmodelled,
            signature=signature,
        )

    def _controlled(self, tick: TickResult, forced: str | None, forbidden: list[str]) -> TickResult:
        """The tick with the person's control of it, after counting the control down and
        checking the breakpoints (`app.agent.control`)."""
        self.control.count_down()
        hits = self.control.breakpoints.check(
            {
                "tick": tick.tick,
                "selected": tick.selected,
                "energies": tick.energies,
                "goal_changes": tick.goal_changes,
                "progressed": tick.progressed,
                "taking_part": tick.taking_part,
            },
            default_window=self.window,
        )
        control = {
            "forced": forced,
            "forced_selected": forced is not None and tick.selected == forced,
            "forbidden": forbidden,
            "left": self.control.view(),
        }
        return dataclasses.replace(
            tick, control=control, breakpoints=tuple(h.as_dict() for h in hits)
        )

    # --- a person's control (force, forbid, breakpoints) ---------------------------------

    def force(self, behaviour: str, ticks: int) -> dict[str, Any]:
        """Select `behaviour` whenever it is executable for the next `ticks` ticks
        (ValueError: bad tick count or name). A behaviour not learned yet may be named:
        the force holds from when it is learned, for the ticks left."""
        self.control.force(_behaviour_name(behaviour), ticks)
        return self.control_view()

    def forbid(self, behaviour: str, ticks: int) -> dict[str, Any]:
        """Never select `behaviour` in the next `ticks` ticks (known yet or not)."""
        self.control.forbid(_behaviour_name(behaviour), ticks)
        return self.control_view()

    def release(self, behaviour: str) -> dict[str, Any]:
        """End a force or ban of `behaviour` (KeyError when it has none)."""
        self.control.release(behaviour)
        return self.control_view()

    def add_breakpoint(self, spec: Mapping[str, Any]) -> dict[str, Any]:
        """Add a breakpoint (`app.agent.breakpoints`; pydantic ValidationError, or
        ValueError when the run has too many); returns it with its id."""
        return self.control.breakpoints.add(SPEC_ADAPTER.validate_python(spec)).as_dict()

    def remove_breakpoint(self, breakpoint_id: int) -> dict[str, Any]:
        """Remove a breakpoint (KeyError when there is none with this id)."""
        return self.control.breakpoints.remove(breakpoint_id).as_dict()

    def control_view(self) -> dict[str, Any]:
        """Forced and forbidden behaviours with their ticks left, and the breakpoints."""
        return {**self.control.view(), "breakpoints": self.control.breakpoints.listed()}

    def _graded(self, state: WorldState) -> WorldState:
        """The decision state with the degrees of `Near X` (option `graded`)."""
        sim = self.sim.state()
        passable = self.sim.memory.passable()
        walks = bfs_distances(sim.robot, lambda c: c == sim.robot or passable(c))
        return self.env.graded_state(state, sim, walks, self.longest)

    def knowledge(self) -> tuple[object, ...]:
        """What a plan depends on besides the state: the network, the objects seen and
        where the robot remembers them, the failed actions, and where the robot stood
        when its current walk began (plans are cached on it, so a walk under way costs
        no search and a new leg is planned from where the robot is)."""
        if not self.intention.moving or self.anchor is None:
            self.anchor = self.sim.robot
        return (
            self.manager.signature(),
            frozenset(self.seen_objects),
            frozenset(self.sim.memory.objects.items()),
            self.failures,
            self.anchor,
        )

    def model(
        self, behaviours: list[Behaviour] | None = None, *, imagine: list[str] | None = None
    ) -> SymbolicModel:
        """The symbolic model of the known behaviours (all of them by default) as the
        robot knows the world now: remembered cells, objects it has seen."""
        if behaviours is None:
            behaviours = self.hierarchy.flatten(
                r.behaviour for r in self.manager.behaviours.values()
            )
        names = self.object_names
        memory = self.sim.memory
        cells = {names[i]: c for i, c in memory.objects.items() if i in names}
        passable = memory.passable()
        reached: dict[Cell, dict[Cell, int]] = {}

        def walk(a: Cell, b: Cell) -> int | None:
            if a not in reached:
                reached[a] = bfs_distances(a, lambda c: c == a or passable(c))
            found_at = reached[a]
            return min((found_at[n] for n in neighbours4(b) if n in found_at), default=None)

        return SymbolicModel(
            behaviours,
            names,
            cells=cells,
            never_findable=[names[i] for i in self.seen_objects if i in names],
            robot=self.sim.robot,
            walk=walk,
            imagine=imagine,
        )

    def _see(self, sim: State) -> None:
        self.seen_objects.update(obj for obj, _cell in sim.known)
        if sim.hand is not None:
            self.seen_objects.add(sim.hand)

    def goal_views(self, state: WorldState) -> list[GoalView]:
        """Every goal as the progress tracker judges it (`app.agent.progress`)."""
        model = self.model()
        serves = self.manager.serves()
        keys: Keys = state.keys
        blind = keys - {normalise(UNEXPLORED)}
        seen = {self.object_names[i] for i in self.seen_objects if i in self.object_names}
        views = []
        for g in self.manager.goals.values():
            serving = frozenset(b for b, served in serves.items() if g.name in served)
            props: set[str] = set()
            explores = False
            for b in serving:
                behaviour = self.manager.behaviours[b].behaviour
                props |= behaviour.pre_keys | behaviour.add_keys | behaviour.delete_keys
                props |= self.hierarchy.propositions(b)
                explores = explores or (behaviour.action or {}).get("type") == "explore"
            named = sum(
                1
                for n in seen
                if {normalise(found(n)), normalise(near(n)), normalise(have(n))} & props
            )
            judged = g.takes_part or g.status is GoalStatus.FAILED
            distance = model.relaxed_distance(keys, g.condition) if judged else float("inf")
            reachable = judged and (
                model.relaxed_distance(blind, g.condition, optimistic=False) < float("inf")
            )
            views.append(
                GoalView(
                    name=g.name,
                    condition=g.condition,
                    status=g.status.value,
                    takes_part=g.takes_part,
                    distance=distance,
                    reachable=reachable,
                    serving=serving,
                    found=named,
                    explores=explores,
                )
            )
        return views

    def _judge(
        self, state: WorldState, selected: str | None, failed: bool, message: str
    ) -> Verdict:
        return self.progress.update(
            self.tick_count,
            self.goal_views(state),
            selected=selected,
            action_failed=failed,
            message=message,
            unknown=self.sim.memory.unknown,
            alternative=self._has_alternative,
        )

    def _has_alternative(self, name: str) -> bool:
        """Whether a known behaviour other than `name`, not suspended, makes something that
        `name` makes besides filling or emptying the hand (so suspending `name` leaves its
        goals a way)."""
        record = self.manager.behaviours.get(name)
        if record is None:
            return False
        hand = {normalise(HAND_FULL), normalise(HAND_EMPTY)}
        makes = record.behaviour.add_keys - hand
        held = self.progress.suspended
        return any(
            other != name and other not in held and not makes.isdisjoint(r.behaviour.add_keys)
            for other, r in self.manager.behaviours.items()
        )

    def _apply_verdict(self, verdict: Verdict) -> list[dict[str, Any]]:
        changes = [self.manager.fail(name, reason) for name, reason in verdict.fail]
        changes += [self.manager.retry(name, why) for name, why in verdict.retry]
        return self._record(changes, "robot")

    def _read_tags(
        self, sim: State, changes: list[dict[str, Any]], replaced: list[dict[str, Any]]
    ) -> tuple[list[str], list[str], list[str], list[TagRejection]]:
        goals: list[str] = []
        behaviours: list[str] = []
        read: list[str] = []
        rejected: list[TagRejection] = []
        for obj in sim.in_tag_range:
            try:
                raw = self._tag_of(obj)
                if self.tags.is_new(obj, raw):
                    self.read_raw[obj] = raw
                    raw = self.sim.faults.read_tag(obj, raw)  # injected tag failure
                reading = self.tags.read(obj, raw, tick=self.tick_count, clock=self.clock)
            except Exception as exc:  # a broken tag never stops the robot (table 3-1)
                log.exception("reading the tag of %s failed", obj)
                reading = None
                rejected.append(TagRejection(obj, f"tag could not be read: {exc}"))
            if reading is None:
                continue
            if reading.tag is None:
                assert reading.rejection is not None
                log.warning("tag of %s rejected: %s", obj, reading.rejection.reason)
                rejected.append(reading.rejection)
                if reading.unreadable and self.tags.failed_reads.get(obj, 0) <= READS_AGAIN:
                    self.sim.read_again(obj)
                continue
            read.append(obj)
            tag = reading.tag
            if reading.replaces is not None:
                replaced.append(self._replace(obj, tag, reading.replaces))
            rejected += self._merge_ontology(obj, tag)
            for g in tag.goals:
                owner = self._defined_by(g.name, "goal", obj)
                if owner is not None:
                    rejected.append(TagRejection(obj, owner))
                    continue
                change = self._learn_goal(g.name, g.condition, g.motivation, obj)
                if change is not None:
                    goals.append(g.name)
                    changes += self._record([change], "robot")
            for b in tag.behaviours:
                owner = self._defined_by(b.name, "behaviour", obj)
                if owner is not None:
                    rejected.append(TagRejection(obj, owner))
                elif self._learn_behaviour(behaviour := b.to_behaviour(), obj):
                    behaviours.append(b.name)
                    if b.network is not None:
                        self.hierarchy.add(behaviour, SubNetwork.from_entry(b.network))
            self.env.add_initial(tag.propositions)
        return goals, behaviours, read, rejected

    # --- ontology and tag versions (app.agent.ontology, app.agent.tags) ---------------

    def _tag_of(self, obj: str) -> Any:
        """An object's raw tag: what a person wrote on it (`write_tag`), else the world's."""
        return self.written_tags[obj] if obj in self.written_tags else self.sim.tag(obj)

    def _learn_goal(
        self,
        name: str,
        condition: str | None,
        motivation: float,
        source: str | None,
        *,
        initial: bool = False,
    ) -> GoalChange | None:
        """Learn a goal with its condition in the ontology's canonical form."""
        if name in self.manager.goals:
            return None
        taught = condition or name
        self.taught_conditions[name] = taught
        return self.manager.add_goal(
            name, self.ontology.canonicalise(taught), motivation, source=source, initial=initial
        )

    def _learn_behaviour(self, behaviour: Behaviour, source: str | None) -> bool:
        """Learn a behaviour in the ontology's canonical form (the taught form is kept)."""
        if not self.manager.add_behaviour(self._canonical(behaviour), source):
            return False
        self.taught[behaviour.name] = behaviour
        return True

    def _canonical(self, behaviour: Behaviour) -> Behaviour:
        if not self.ontology:
            return behaviour
        return self.ontology.behaviour(behaviour, self.object_names.values())

    def _merge_ontology(self, obj: str, tag: Any) -> list[TagRejection]:
        """Merge a tag's ontology (untrusted: `Ontology.merge` with what the robot knows
        without this tag); every goal, behaviour and the state are mapped again when it
        changed anything. The refused entries, as rejections with their reasons."""
        if tag.ontology is None or not self.use_ontology:
            return []
        before = self.ontology.version
        known, protected = self._known_terms(obj)
        refused = self.ontology.merge(
            tag.ontology, source=obj, known=known.__contains__, protected=protected.__contains__
        )
        if self.ontology.version != before:
            self.env.set_ontology(self.ontology)
            self.manager.remap(
                lambda name, b: self._canonical(self.taught.get(name, b)),
                lambda goal, c: self.ontology.canonicalise(self.taught_conditions.get(goal, c)),
            )
        return [TagRejection(obj, f"ontology entry ignored: {why}") for why in refused]

    def _known_terms(self, obj: str) -> tuple[frozenset[str], frozenset[str]]:
        """The terms the robot knows without tag `obj` (its senses, the scenario, the goals,
        behaviours and propositions of every other source), and the protected ones among
        them: sensed terms and those of other sources' goal conditions."""
        props: list[str] = [*self.env.vocabulary, *self.spec.state]
        goals: list[str] = []
        for name, record in self.manager.behaviours.items():
            if record.source != obj:
                b = self.taught.get(name, record.behaviour)
                props += [*b.precondition_names, *b.add, *b.delete]
        for name, goal in self.manager.goals.items():
            if goal.source != obj:
                goals.append(self.taught_conditions.get(name, goal.condition))
        for other, tag in self.tags.tags.items():
            if other != obj:
                props += list(tag.propositions)
        protected = known_terms([*self.env.vocabulary, *goals])
        return known_terms(props) | protected, protected

    def _replace(self, obj: str, tag: Any, older: Any) -> dict[str, Any]:
        """A newer version of a maker's tag: the behaviours the older one taught are
        forgotten (the new version teaches its own); goals stay as they are, with a
        person's decisions on them, and new goals are learned as from any tag."""
        withdrawn = self.manager.withdraw_behaviours(obj)
        for name in withdrawn:
            self.taught.pop(name, None)
        if self.intention.behaviour in withdrawn:
            self.intention = _Intention()
        self.activation = {k: v for k, v in self.activation.items() if k not in withdrawn}
        return {
            "object": obj,
            "maker": tag.metadata.maker,
            "version": tag.metadata.version,
            "previous": older.metadata.version,
            "withdrawn": withdrawn,
        }

    def _defined_by(self, name: str, kind: str, obj: str) -> str | None:
        """Why tag `obj` may not define this goal or behaviour, or None if it may.

        Names are compared as propositions are (case folded, white space collapsed). A
        tag defines nothing that another source (the scenario or another tag) defined
        first, whatever it says: the first definition stays and the attempt is recorded
        (issue 8: a tag read first can no longer quietly take over a name later). The
        same tag read again is idempotent.
        """
        records: Mapping[str, Any] = (
            self.manager.goals if kind == "goal" else self.manager.behaviours
        )
        key = normalise(name)
        for known, record in records.items():
            if normalise(known) == key and record.source != obj:
                return (
                    f"{kind} {known} already defined by {source_words(record.source)}; "
                    "this tag's definition is ignored"
                )
        return None

    def _committed(self, behaviours: list[Behaviour], state: WorldState) -> list[str]:
        """The commitment extension's C(t) (module docstring); [] when it is off."""
        if self.commitment <= 0:
            return []
        return committed_behaviours(self.intention, behaviours, state, self._known)

    def _chosen(
        self, choice: Choice, behaviours: list[Behaviour], state: WorldState
    ) -> tuple[Decision, str]:
        """The decision a policy outside the network made, and why it was refused if it was."""
        executable = frozenset(b.name for b in behaviours if b.is_executable(state))
        selected, refused = choice.behaviour, ""
        if selected is not None and selected not in executable:
            known = selected in {b.name for b in behaviours}
            why = "is not executable now" if known else "is not in the network"
            selected, refused = None, f"chosen behaviour {selected!r} {why}"
        decision = Decision(
            selected=selected,
            energies={},
            links=(),
            executable=executable,
            threshold=0.0,
            iterations=0,
        )
        return decision, refused

    def _known(self, name: str) -> Behaviour | None:
        record = self.manager.behaviours.get(name)
        return record.behaviour if record is not None else None

    def _runs(self, selected: str | None, descent: Descent | None) -> Behaviour | None:
        """The behaviour whose action runs: the selected one, or, under a high-level
        behaviour, the low-level one its sub-networks chose (None: the robot waits)."""
        if descent is not None:
            return descent.leaf
        return self.manager.behaviours[selected].behaviour if selected is not None else None

    def _act(self, behaviour: Behaviour | None) -> tuple[StepResult, Action | None, str]:
        if behaviour is None:
            return self.sim.step(Action(ActionType.WAIT)), None, ""
        try:
            action = Action.from_data(behaviour.action)
        except ValueError as exc:
            self.failures += 1
            message = f"{behaviour.name}: {exc}"
            log.warning("behaviour failed: %s", message)
            return self.sim.step(Action(ActionType.WAIT)), None, message
        result = self.sim.step(action, fault=self.sim.faults.action_fails(behaviour.name))
        if not result.ok:
            self.failures += 1
            log.info("behaviour %s failed: %s", behaviour.name, result.message)
            return result, action, ""
        self.env.apply(behaviour.add, behaviour.delete)
        if result.used is not None:
            self.used_by[result.used] = behaviour.name
        return result, action, ""

    def _remember(self, decision: Decision, result: StepResult, action: Action | None) -> bool:
        """Keep what the commitment extension needs for the next tick; True when the
        intention was kept as it was.

        A failed action leaves the intention as it was, so a committed behaviour is retried
        rather than dropped (a transient failure, table 3-1), for at most RETRY_LIMIT
        failures in a row; then the failure ends the intention as before.
        """
        if action is not None and not result.ok and self.retries < RETRY_LIMIT:
            self.retries += 1
            return True
        self.retries = 0
        self.intention = _Intention(
            behaviour=decision.selected,
            ok=result.ok and action is not None,
            moving=under_way(action, result),
            executable=decision.executable,
        )
        return False

    def _record(self, changes: list[GoalChange], origin: str) -> list[dict[str, Any]]:
        out = []
        for change in changes:
            key = f"{change.goal}:{change.change.value}"
            self.event_ticks.setdefault(key, self.tick_count)
            out.append({**change.as_dict(), "origin": origin, "tick": self.tick_count})
        return out

    def _run_script(self, now: int, changes: list[dict[str, Any]]) -> None:
        for index, entry in enumerate(self.script):
            if index in self.script_done:
                continue
            if entry.tick is not None:
                due = now >= entry.tick
            else:
                assert entry.after is not None
                at = self.event_ticks.get(f"{entry.after.goal}:{entry.after.change.value}")
                due = at is not None and now >= at + entry.delay
            if not due:
                continue
            self.script_done.add(index)
            if entry.action == "write_tag":
                assert entry.object is not None
                if entry.object in self.object_names:
                    self.written_tags[entry.object] = entry.tag
                else:
                    log.warning("script entry %d writes a tag on unknown %s", index, entry.object)
                continue
            assert entry.goal is not None
            try:
                change = self._apply_user_action(entry.action, entry.goal, entry.value)
            except (KeyError, ValueError) as exc:
                log.warning(
                    "script entry %d (%s %s) failed: %s", index, entry.action, entry.goal, exc
                )
                continue
            changes += self._record([change], "script")

    def _apply_user_action(self, action: str, goal: str, value: float | None) -> GoalChange:
        if action == "set_motivation":
            assert value is not None
            return self.manager.set_motivation(goal, value)
        if action == "approve":
            return self.manager.approve(goal)
        if action == "cancel":
            return self.manager.cancel(goal)
        return self._restart(goal)

    # --- goal control (a person, through the web GUI) ------------------------------------

    def set_motivation(self, goal_name: str, value: float) -> dict[str, Any]:
        """Set a goal's motivation (finite, 0 to 1). KeyError: unknown goal; ValueError: value."""
        return self._user(self.manager.set_motivation(goal_name, value))

    def approve(self, goal_name: str, motivation: float | None = None) -> dict[str, Any]:
        return self._user(self.manager.approve(goal_name, motivation))

    def cancel(self, goal_name: str) -> dict[str, Any]:
        return self._user(self.manager.cancel(goal_name))

    def restart(self, goal_name: str) -> dict[str, Any]:
        return self._user(self._restart(goal_name))

    def _user(self, change: GoalChange) -> dict[str, Any]:
        self.pending.append({**change.as_dict(), "origin": "user", "tick": self.tick_count})
        return self.manager.goal(change.goal).info()

    def _restart(self, goal_name: str) -> GoalChange:
        """Restore the goal's object's initial propositions, put back the objects used for
        it (where they started; the robot remembers that place), make it active (§5.1.3)."""
        record = self.manager.check_restart(goal_name)
        source = record.source
        if source is None:
            initial = list(self.spec.state)
        else:
            tag = self.tags.tags.get(source)
            initial = list(tag.propositions) if tag is not None else []
        owned = [*self.manager.owned_propositions(source), *initial]
        made_true, made_false = self.env.restore(owned, initial)
        serves = self.manager.serves()
        used = [obj for obj, b in self.used_by.items() if goal_name in serves.get(b, frozenset())]
        back = self.sim.respawn(used)
        for obj in back:
            self.used_by.pop(obj, None)
            cell = self.sim.state().object(obj).cell
            if cell is not None:
                self.sim.memory.place(obj, cell)
        detail = {"made_true": made_true, "made_false": made_false, "respawned": back}
        return self.manager.restart(goal_name, detail)

    # --- read-only views ---------------------------------------------------------------

    def current_state(self) -> WorldState:
        return self.env.world_state(self.sim.state())

    def goals(self) -> list[dict[str, Any]]:
        """Every known goal: name, condition, motivation, status, source tag."""
        return [g.info() for g in self.manager.goals.values()]

    def behaviours(self) -> list[dict[str, Any]]:
        """Every known behaviour: lists, action, source tag, whether it is in the network."""
        return [
            {**behaviour_data(r.behaviour, r.source), "in_network": self.manager.in_network(name)}
            for name, r in self.manager.behaviours.items()
        ]

    def tag_raw(self, object_id: str) -> str | None:
        """The raw content of an object's wireless tag as the robot reads it, as text.

        The content the wireless tag manager is handed, unvalidated: a tag written as
        text comes back as it is (bytes decoded as UTF-8, undecodable bytes replaced), so
        a broken tag keeps its broken text; a tag written as JSON data comes back as
        compact JSON text (the form whose size is checked against `max_tag_bytes`).
        None for an unknown object or one without a tag.
        """
        try:
            raw = (
                self.read_raw[object_id] if object_id in self.read_raw else self._tag_of(object_id)
            )
        except KeyError:
            return None
        if raw is None:
            return None
        if isinstance(raw, str):
            return raw
        if isinstance(raw, bytes):
            return raw.decode("utf-8", errors="replace")
        try:
            return json.dumps(raw, separators=(",", ":"), ensure_ascii=False, default=str)
        except (RecursionError, ValueError, TypeError):
            return f"<tag data that cannot be written as JSON: {type(raw).__name__}>"

    @property
    def uses_compiled_loops(self) -> bool:
        """Whether this agent's decisions run the numpy backend's compiled loops
        (`app.engine.kernels`): a Maes-family strategy on the numpy backend."""
        backend = str(self.engine_options.get("backend", Backend.NUMPY))
        return (
            self.spec.strategy in MAES_FAMILY and backend == Backend.NUMPY and kernels.available()
        )

    def network(self) -> dict[str, Any]:
        """The network of the current world state: nodes (goal, behaviour, proposition), links."""
        state = self.current_state()
        behaviours = self.manager.network_behaviours()
        goals = self.manager.network_goals(state, self.motivation_scale)
        links = build_links(behaviours, goals, state)
        nodes: list[dict[str, Any]] = [
            {"id": g.name, "kind": "goal", "energy": g.motivation} for g in goals
        ]
        nodes += [
            {"id": b.name, "kind": "behaviour", "energy": self.energies.get(b.name, 0.0)}
            for b in behaviours
        ]
        for node in nodes:
            if node["kind"] == "behaviour" and self.hierarchy.is_high_level(node["id"]):
                node["subnetwork"] = self.hierarchy.view((node["id"],), state)
        taken = {n["id"] for n in nodes}
        for link in links:
            if link.source not in taken:
                taken.add(link.source)
                nodes.append({"id": link.source, "kind": "proposition", "energy": None})
        if self.ontology:
            self._add_matches(nodes)
        return {"nodes": nodes, "links": [link.as_dict() for link in links]}

    def _add_matches(self, nodes: list[dict[str, Any]]) -> None:
        """Each node's ontology matches ("Have Cup ≡ Have Mug", "Have Mug ⊑ Have
        Container") as `matches`: a behaviour's and a goal's from their taught lists, a
        proposition's those that end in it (only nodes with a match get the key)."""
        by_proposition: dict[str, list[str]] = {}
        for node in nodes:
            if node["kind"] == "behaviour" and node["id"] in self.taught:
                b = self.taught[node["id"]]
                found = self.ontology.matches([*b.precondition_names, *b.add, *b.delete])
            elif node["kind"] == "goal" and node["id"] in self.taught_conditions:
                found = self.ontology.matches([self.taught_conditions[node["id"]]])
            else:
                continue
            if found:
                node["matches"] = [m.text() for m in found]
            for m in found:
                texts = by_proposition.setdefault(normalise(m.canonical), [])
                if m.text() not in texts:
                    texts.append(m.text())
        for node in nodes:
            if node["kind"] == "proposition" and normalise(node["id"]) in by_proposition:
                node["matches"] = by_proposition[normalise(node["id"])]

    def world(self) -> dict[str, Any]:
        """The robot's view: memory map rows (legend of tables 4-15/5-1), robot, path, objects."""
        sim = self.sim.state()
        markers = self.sim.markers()
        known = dict(sim.known)
        objects = []
        for o in sim.objects:
            if o.id not in known and not o.held:
                continue
            objects.append(
                {
                    "id": o.id,
                    "name": o.name,
                    "kind": o.kind,
                    "position": list(known[o.id]) if o.id in known else None,
                    "held": o.held,
                    "marker": markers[o.id],
                    "tag_read": o.id in self.tags.tags,
                    "tag_rejected": (
                        self.tags.rejections[o.id].reason if o.id in self.tags.rejections else None
                    ),
                }
            )
        return {
            "width": self.sim.grid.width,
            "height": self.sim.grid.height,
            "memory": self.sim.memory.rows(markers, sim.robot),
            "robot": list(sim.robot),
            "path": [list(c) for c in sim.path],
            "held": sim.hand,
            "objects": objects,
            "tick": self.tick_count,
        }

    def state(self) -> list[str]:
        """The true propositions now."""
        return self.current_state().names()

    def objective(self) -> list[str]:
        """The goals that count as success: the world's `objective`, else every known goal
        that is not about exploring."""
        if self.world_spec.objective is not None:
            return list(self.world_spec.objective)
        return [g.name for g in self.manager.goals.values() if counts_for_objective(g.condition)]

    def objective_completed(self) -> bool:
        names = self.objective()
        return bool(names) and all(
            n in self.manager.goals and self.manager.goals[n].status is GoalStatus.COMPLETED
            for n in names
        )

    def all_goals_completed(self) -> bool:
        goals = [g for g in self.manager.goals.values() if g.status is not GoalStatus.CANCELLED]
        return bool(goals) and all(g.status is GoalStatus.COMPLETED for g in goals)

    # --- snapshots ---------------------------------------------------------------------

    def snapshot(self) -> dict[str, Any]:
        """Everything needed to continue the run exactly (JSON-serialisable)."""
        version, internal, gauss = self.rng.getstate()
        data = {
            "version": SNAPSHOT_VERSION,
            "scenario": self.spec.name,
            "seed": self.seed,
            "require_approval": self.require_approval,
            "tick": self.tick_count,
            "world": self.sim.to_data(),
            "tags": self.tags.to_data(),
            "internal": list(self.env.internal.values()),
            "network": self.manager.to_data(),
            "activation": dict(self.activation),
            "energies": dict(self.energies),
            "rng": [version, list(internal), gauss],
            "intention": {
                "behaviour": self.intention.behaviour,
                "ok": self.intention.ok,
                "moving": self.intention.moving,
                "executable": sorted(self.intention.executable),
            },
            "used_by": dict(self.used_by),
            "event_ticks": dict(self.event_ticks),
            "script_done": sorted(self.script_done),
            "pending": list(self.pending),
            "signature": [list(part) for part in self.signature] if self.signature else None,
            "failures": self.failures,
            "retries": self.retries,
            "progress": self.progress.to_data(),
            "seen_objects": sorted(self.seen_objects),
            "ontology": self.ontology.to_data(),
            "taught": [behaviour_data(b, None) for b in self.taught.values()],
            "taught_conditions": dict(self.taught_conditions),
            "written_tags": dict(self.written_tags),
            "hierarchy": self.hierarchy.to_data(),
            "control": self.control.to_data(),
        }
        json.dumps(data)  # fail here, not in the caller, if something is not JSON
        return data

    @classmethod
    def restore(cls, spec: ScenarioSpec, snapshot: Mapping[str, Any]) -> Agent:
        """An agent that continues exactly where `snapshot` was taken."""
        if snapshot.get("version") != SNAPSHOT_VERSION:
            raise ValueError(f"unsupported snapshot version {snapshot.get('version')!r}")
        agent = cls(
            spec, seed=int(snapshot["seed"]), require_approval=bool(snapshot["require_approval"])
        )
        agent.tick_count = int(snapshot["tick"])
        agent.sim.load_data(snapshot["world"])
        agent.tags.load_data(snapshot["tags"])
        agent.env.internal = {}
        agent.env.add_initial(snapshot["internal"])
        agent.manager.load_data(snapshot["network"])
        agent.activation = {k: float(v) for k, v in dict(snapshot["activation"]).items()}
        agent.energies = {k: float(v) for k, v in dict(snapshot["energies"]).items()}
        version, internal, gauss = snapshot["rng"]
        agent.rng.setstate((int(version), tuple(int(v) for v in internal), gauss))
        intention = snapshot["intention"]
        agent.intention = _Intention(
            behaviour=intention["behaviour"],
            ok=bool(intention["ok"]),
            moving=bool(intention["moving"]),
            executable=frozenset(intention["executable"]),
        )
        agent.used_by = dict(snapshot["used_by"])
        agent.event_ticks = {k: int(v) for k, v in dict(snapshot["event_ticks"]).items()}
        agent.script_done = {int(i) for i in snapshot["script_done"]}
        agent.pending = [dict(p) for p in snapshot["pending"]]
        signature = snapshot["signature"]
        agent.signature = (
            (tuple(signature[0]), tuple(signature[1])) if signature is not None else None
        )
        agent.failures = int(snapshot["failures"])
        agent.retries = int(snapshot.get("retries", 0))
        if "progress" in snapshot:
            agent.progress.load_data(snapshot["progress"])
        agent.seen_objects = set(snapshot.get("seen_objects", ()))
        if "ontology" in snapshot:
            agent.ontology = Ontology.from_data(snapshot["ontology"])
            agent.env.set_ontology(agent.ontology)
            agent.taught = {item["name"]: behaviour_from_data(item) for item in snapshot["taught"]}
            agent.taught_conditions = dict(snapshot["taught_conditions"])
            agent.written_tags = dict(snapshot["written_tags"])
        if "hierarchy" in snapshot:
            agent.hierarchy.load_data(snapshot["hierarchy"])
        if "control" in snapshot:
            agent.control.load_data(snapshot["control"])
        return agent


def decision_view(
    network: BehaviourNetwork,
    decision: Decision,
    *,
    steps: bool = True,
    structure: dict[str, Any] | None = None,
    links: Sequence[Link] | None = None,
) -> dict[str, Any]:
    """A recorded decision as JSON data: the `DecisionRecord` (with its iterations when
    `steps`), the committed behaviours, and the structure of the network it was made on
    (nodes without energies, the decision state's links), so energies and links belong to
    one state. `structure`: that structure already made (equal to what would be made);
    `links`: the decision's links, already read."""
    assert decision.record is not None
    if structure is None:
        nodes: list[dict[str, Any]] = [
            {"id": g.name, "kind": "goal", "motivation": g.motivation} for g in network.goals
        ]
        nodes += [{"id": b.name, "kind": "behaviour"} for b in network.behaviours]
        taken = {n["id"] for n in nodes}
        made = [link.as_dict() for link in (decision.links if links is None else links)]
        for link in made:
            if link["source"] not in taken:
                taken.add(link["source"])
                nodes.append({"id": link["source"], "kind": "proposition"})
        structure = {"nodes": nodes, "links": made}
    return {
        "decision": decision.record.as_dict(steps=steps),
        "committed": list(decision.committed),
        "network": structure,
    }
