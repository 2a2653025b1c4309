"""Hierarchical networks: a high-level behaviour runs its own low-level network (§3.4, §5.1.2).

§3.4: "the behaviour network would select a high-level behaviour ... and use that to
generate a low-level behaviour network to select the appropriate actuators to achieve it"
(after Nicolescu and Matarić 2002, Lee and Cho 2014); §5.1.2 assumed the high-level
behaviour simply succeeds. Here it is built. A behaviour with a `network` (goals and
behaviours, on a tag or in a scenario; bounds in `app.scenarios.subnetworks`) is
*high-level*:

- **Lists.** Its preconditions say when it may start, as for any behaviour. Its add list
  is what it promises the network it belongs to; left empty, it is its sub-goals'
  conditions. It has no action of its own.
- **Running.** While the parent network selects it, its sub-network makes one decision per
  tick with the engine's `BehaviourNetwork` (same strategy, parameters and options as the
  top level): its goals are the sub-goals whose condition is still false (motivation
  scaled as at the top), its behaviours those serving them (the top level's rule,
  `BehaviourNetworkManager`), its activation carried over from its own last decision,
  with its own commitment (`app.agent.commitment`, one `Intention` per sub-network). A
  selected behaviour that is high-level in turn descends again; the low-level behaviour
  reached at the bottom is the one whose action the robot carries out and whose lists
  apply when the action succeeds.
- **Success.** After the action, from the deepest level up, a high-level behaviour whose
  sub-goals all hold *succeeds*: its add and delete lists apply to the internal
  propositions and its sub-network (and those under it) start afresh next time. One whose
  sub-goals hold already when it is selected succeeds at once and the robot waits that
  tick (as a behaviour without an action does).
- **Blocked.** A sub-network has no exploring of its own to fall back on, so it must not
  idle or wander. A sub-goal is *open* when its condition is false and reachable from the
  state by the sub-network's own behaviours with delete lists ignored (the relaxed
  fixpoint R = S ∪ ⋃{add(B) : pre(B) ⊆ R} over the flattened sub-network, `flatten`): a
  tea network whose robot holds the bread has no open goal, since nothing in it empties
  the hand. Inside a sub-network a behaviour *can act* when it is executable, serves an
  open sub-goal, and *advances* (add(B) ⊄ S or del(B) ∩ S ≠ ∅: `Go to Kettle` next to
  the kettle does not) or, if high-level, can act itself; a high-level behaviour can act
  when its sub-goals all hold or some behaviour of its sub-network can. A selection
  that cannot act is treated as not executable this tick: the selection
  passes to the most activated executable behaviour of the same network that can (its
  commitment bonus included; ties to the earlier), or nobody. At the top level this hands
  the tick to `Move to Unexplored` while the objects a sub-network needs are not found.
  The energies were already spread and the reset policy applied to the blocked one.
- **Losing selection mid-way** (another behaviour wins in the parent network): the
  sub-network keeps its activation (option `subnetwork_activation`: `keep`, the default,
  resumes where it was; `reset` starts it from zero) but drops its intention, because the
  walk it was committed to was broken off by the parent's choice.
- **Failure propagates.** A failed low-level action is a failed action of every behaviour
  on the chain up to the top (the top's retry limit and `ACTION_RETRIES` act on the
  top-level behaviour, failing its goals); a sub-network that gets nowhere shows as a
  top-level goal that does not progress, because the progress tracker measures distance
  over the flattened behaviours (`flatten`), so the goal fails after F ticks of effort.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from app.agent.commitment import Intention, committed_behaviours
from app.agent.environment import EnvironmentManager
from app.agent.network_manager import (
    BehaviourNetworkManager,
    behaviour_data,
    behaviour_from_data,
)
from app.agent.tags import TagBehaviour
from app.engine.links import build_links
from app.engine.model import Behaviour, Goal, WorldState, normalise
from app.engine.network import BehaviourNetwork, Decision, Parameters
from app.engine.selection import choose, competitors
from app.engine.vocabulary import GoalStatus
from app.scenarios.build import behaviour_from_spec
from app.scenarios.schema import BehaviourSpec
from app.sim.world import State

Path = tuple[str, ...]
"""The high-level behaviours from the top down to one sub-network: ("Make Breakfast",
"Make Tea") is Make Tea's network inside Make Breakfast's."""
PATH_SEPARATOR = " / "


@dataclass(frozen=True)
class SubNetwork:
    """A high-level behaviour's own network: sub-goals, behaviours, and the sub-networks of
    those behaviours that are high-level in turn."""

    goals: tuple[Goal, ...]
    behaviours: tuple[Behaviour, ...]
    children: Mapping[str, SubNetwork] = field(default_factory=dict)

    @property
    def conditions(self) -> tuple[str, ...]:
        return tuple(g.condition for g in self.goals)

    def achieved(self, state: WorldState) -> bool:
        """Every sub-goal's condition holds."""
        return all(normalise(c) in state.keys for c in self.conditions)

    @classmethod
    def from_entry(cls, network: Any) -> SubNetwork:
        """From a validated scenario `NetworkSpec` or tag `TagNetwork`."""
        goals = tuple(
            Goal(g.name, g.condition or g.name, float(g.motivation)) for g in network.goals
        )
        behaviours = []
        children: dict[str, SubNetwork] = {}
        for entry in network.behaviours:
            behaviours.append(_behaviour(entry))
            if entry.network is not None:
                children[entry.name] = cls.from_entry(entry.network)
        return cls(goals, tuple(behaviours), children)

    def to_data(self) -> dict[str, Any]:
        return {
            "goals": [
                {"name": g.name, "condition": g.condition, "motivation": g.motivation}
                for g in self.goals
            ],
            "behaviours": [
                {
                    **behaviour_data(b, None),
                    "network": self.children[b.name].to_data() if b.name in self.children else None,
                }
                for b in self.behaviours
            ],
        }

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> SubNetwork:
        goals = tuple(
            Goal(g["name"], g["condition"], float(g["motivation"])) for g in data["goals"]
        )
        behaviours = tuple(behaviour_from_data(b) for b in data["behaviours"])
        children = {
            b["name"]: cls.from_data(b["network"])
            for b in data["behaviours"]
            if b.get("network") is not None
        }
        return cls(goals, behaviours, children)


def _behaviour(entry: Any) -> Behaviour:
    if isinstance(entry, TagBehaviour):
        return entry.to_behaviour()
    if isinstance(entry, BehaviourSpec):
        return behaviour_from_spec(entry)
    raise TypeError(f"not a behaviour entry: {type(entry).__name__}")


def path_name(path: Path) -> str:
    return PATH_SEPARATOR.join(path)


@dataclass
class Level:
    """What one sub-network carries between ticks."""

    activation: dict[str, float] = field(default_factory=dict)
    energies: dict[str, float] = field(default_factory=dict)
    intention: Intention = field(default_factory=Intention)
    selected: str | None = None


@dataclass(frozen=True)
class LevelRecord:
    """One sub-network's decision in a tick (the tick record's `subnetworks`)."""

    path: Path
    goals: tuple[str, ...]
    """Sub-goals taking part (condition still false)."""
    selected: str | None
    energies: dict[str, float]
    executable: frozenset[str]
    committed: tuple[str, ...] = ()
    blocked: tuple[str, ...] = ()
    """High-level behaviours of this network that were executable but could not act."""
    threshold: float = 0.0
    iterations: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "behaviour": self.path[-1],
            "path": list(self.path),
            "goals": list(self.goals),
            "selected": self.selected,
            "energies": dict(self.energies),
            "executable": sorted(self.executable),
            "committed": list(self.committed),
            "blocked": list(self.blocked),
            "threshold": self.threshold,
            "iterations": self.iterations,
        }


@dataclass(frozen=True)
class Descent:
    """What the hierarchy chose under a selected high-level behaviour in one tick."""

    chain: tuple[Path, ...]
    """Every sub-network that ran, top down."""
    levels: tuple[LevelRecord, ...]
    leaf: Behaviour | None
    """The low-level behaviour whose action runs; None: the robot waits (the deepest
    high-level behaviour succeeded at once, or nothing could act)."""


class Hierarchy:
    """The robot's high-level behaviours' sub-networks and their state between ticks."""

    def __init__(
        self,
        *,
        strategy: str,
        params: Parameters,
        options: Mapping[str, Any],
        motivation_scale: float = 1.0,
        commitment: float = 0.0,
        relevance: bool = False,
        activation: Literal["keep", "reset"] = "keep",
    ) -> None:
        self.strategy = strategy
        self.params = params
        self.options = dict(options)
        self.motivation_scale = motivation_scale
        self.commitment = commitment
        self.relevance = relevance
        self.keep = activation == "keep"
        self.networks: dict[str, SubNetwork] = {}
        """Top-level behaviour name → its sub-network."""
        self.tops: dict[str, Behaviour] = {}
        self.levels: dict[Path, Level] = {}
        self.chain: tuple[Path, ...] = ()
        """The sub-networks that ran in the last tick."""
        self._managers: dict[Path, BehaviourNetworkManager] = {}

    # --- learning ----------------------------------------------------------------------

    def add(self, behaviour: Behaviour, network: SubNetwork) -> None:
        """Know `behaviour` as high-level (the first definition of a name stays)."""
        if behaviour.name not in self.networks:
            self.networks[behaviour.name] = network
            self.tops[behaviour.name] = behaviour

    def is_high_level(self, name: str | None) -> bool:
        return name is not None and name in self.networks

    def network_at(self, path: Path) -> SubNetwork:
        sub = self.networks[path[0]]
        for name in path[1:]:
            sub = sub.children[name]
        return sub

    def behaviour_at(self, path: Path) -> Behaviour:
        if len(path) == 1:
            return self.tops[path[0]]
        parent = self.network_at(path[:-1])
        return next(b for b in parent.behaviours if b.name == path[-1])

    # --- one sub-network ---------------------------------------------------------------

    def _manager(self, path: Path, sub: SubNetwork, state: WorldState) -> BehaviourNetworkManager:
        """The sub-network's goals and behaviours under the top level's rules; a sub-goal
        takes part while its condition is false."""
        manager = self._managers.get(path)
        if manager is None:
            manager = self._managers[path] = BehaviourNetworkManager()
            for g in sub.goals:
                manager.add_goal(g.name, g.condition, g.motivation, source=None, initial=True)
            for b in sub.behaviours:
                manager.add_behaviour(b, None)
        for record in manager.goals.values():
            holds = normalise(record.condition) in state.keys
            record.status = GoalStatus.COMPLETED if holds else GoalStatus.ACTIVE
        return manager

    def members(self, path: Path, state: WorldState) -> tuple[list[Behaviour], list[Goal]]:
        """The behaviours and goals that make up the sub-network at `path` in `state`."""
        manager = self._manager(path, self.network_at(path), state)
        return (
            manager.network_behaviours(),
            manager.network_goals(state, self.motivation_scale),
        )

    def can_act(self, path: Path, state: WorldState) -> bool:
        """Its sub-goals all hold (it succeeds at once), or some behaviour of its network is
        executable and, if high-level, can act (module docstring)."""
        sub = self.network_at(path)
        if sub.achieved(state):
            return True
        behaviours, _goals = self.members(path, state)
        stuck = self._stuck(path, behaviours, state)
        return any(b.is_executable(state) and b.name not in stuck for b in behaviours)

    def open_goals(self, path: Path, state: WorldState) -> set[str]:
        """The sub-goals at `path` whose condition is false and relaxed-reachable
        (module docstring)."""
        sub = self.network_at(path)
        reached = set(state.keys)
        flat = [
            b
            for x in sub.behaviours
            for b in (
                _flattened(x, sub.children[x.name], (x.name,)) if x.name in sub.children else [x]
            )
        ]
        grew = True
        while grew:
            grew = False
            for b in flat:
                if b.pre_keys <= reached and not b.add_keys <= reached:
                    reached |= b.add_keys
                    grew = True
        return {
            g.name
            for g in sub.goals
            if normalise(g.condition) not in state.keys and normalise(g.condition) in reached
        }

    def _stuck(self, path: Path, behaviours: Sequence[Behaviour], state: WorldState) -> set[str]:
        """The executable behaviours of the sub-network at `path` that cannot act: serving
        no open sub-goal, not advancing, or high-level and unable to act."""
        sub = self.network_at(path)
        open_goals = self.open_goals(path, state)
        serves = self._managers[path].serves()
        out = set()
        for b in behaviours:
            if not b.is_executable(state):
                continue
            if not serves.get(b.name, frozenset()) & open_goals:
                out.add(b.name)
            elif b.name in sub.children:
                if not self.can_act((*path, b.name), state):
                    out.add(b.name)
            elif not advances(b, state):
                out.add(b.name)
        return out

    def blocked(self, parent: Path, names: Iterable[str], state: WorldState) -> set[str]:
        """The high-level behaviours among `names` (of the network at `parent`, () for the
        top level) that cannot act in `state`."""
        children = self.networks if not parent else self.network_at(parent).children
        return {n for n in names if n in children and not self.can_act((*parent, n), state)}

    def _decide(
        self, path: Path, state: WorldState, rng: random.Random
    ) -> tuple[LevelRecord, str | None]:
        sub = self.network_at(path)
        manager = self._manager(path, sub, state)
        behaviours = manager.network_behaviours()
        goals = manager.network_goals(state, self.motivation_scale)
        options = self.options
        if self.relevance:
            options = {**options, "environment_weights": manager.relevance_weights()}
        network = BehaviourNetwork(
            behaviours, goals, strategy=self.strategy, params=self.params, options=options
        )
        level = self.levels.setdefault(path, Level())
        names = {b.name for b in behaviours}
        network.activation = {k: v for k, v in level.activation.items() if k in names}
        network.rng = rng
        committed: list[str] = []
        if self.commitment > 0:
            by_name = {b.name: b for b in sub.behaviours}
            committed = committed_behaviours(level.intention, behaviours, state, by_name.get)
        decision = network.decide(state, committed=committed)
        level.activation = dict(network.activation)
        level.energies = dict(decision.energy_dict)
        blocked = self._stuck(path, behaviours, state)
        selected = fallback(decision, blocked, [b.name for b in behaviours])
        level.selected = selected
        record = LevelRecord(
            path=path,
            goals=tuple(g.name for g in goals),
            selected=selected,
            energies=dict(decision.energy_dict),
            executable=decision.executable,
            committed=decision.committed,
            blocked=tuple(sorted(blocked)),
            threshold=decision.threshold,
            iterations=decision.iterations,
        )
        return record, selected

    # --- the tick ----------------------------------------------------------------------

    def descend(self, name: str | None, state: WorldState, rng: random.Random) -> Descent | None:
        """Run the sub-networks under the top level's selection `name` (None when it is not
        high-level), and leave those that ran last tick and not now."""
        if not self.is_high_level(name):
            self._leave(())
            return None
        assert name is not None
        path: Path = (name,)
        chain: list[Path] = []
        levels: list[LevelRecord] = []
        leaf: Behaviour | None = None
        while True:
            chain.append(path)
            sub = self.network_at(path)
            if sub.achieved(state):
                break
            record, selected = self._decide(path, state, rng)
            levels.append(record)
            if selected is None:
                break
            if selected in sub.children:
                path = (*path, selected)
                continue
            leaf = next(b for b in sub.behaviours if b.name == selected)
            break
        self._leave(tuple(chain))
        return Descent(tuple(chain), tuple(levels), leaf)

    def _leave(self, chain: tuple[Path, ...]) -> None:
        """Sub-networks that ran last tick but not in `chain` lost selection mid-way."""
        for path in self.chain:
            if path in chain:
                continue
            level = self.levels.get(path)
            if level is None:
                continue
            if self.keep:
                level.intention = Intention()
                level.selected = None
            else:
                del self.levels[path]
        self.chain = chain

    def remember(
        self,
        descent: Descent,
        succeeded: Sequence[Path],
        *,
        ok: bool,
        leaf_under_way: bool,
        keep: bool,
    ) -> None:
        """Each sub-network's intention, for its own commitment (call after `settle`): the
        deepest one's is the top level's rule for the leaf's action; a level whose
        selection is high-level is under way until that behaviour succeeds. `keep`: a failed
        action being retried keeps every intention as it was."""
        if keep:
            return
        for record in descent.levels:
            level = self.levels.get(record.path)
            if level is None or record.selected is None:
                continue
            if record.selected in self.network_at(record.path).children:
                moving = (*record.path, record.selected) not in succeeded
            else:
                moving = leaf_under_way
            level.intention = Intention(
                behaviour=record.selected, ok=ok, moving=moving, executable=record.executable
            )

    def settle(self, descent: Descent, env: EnvironmentManager, sim: State) -> list[Path]:
        """After the action: from the deepest sub-network up, a high-level behaviour whose
        sub-goals all hold succeeds, its lists apply, and its sub-networks start afresh.
        Returns the paths that succeeded, deepest first."""
        succeeded: list[Path] = []
        for path in reversed(descent.chain):
            state = env.world_state(sim)
            if not self.network_at(path).achieved(state):
                continue
            behaviour = self.behaviour_at(path)
            env.apply(behaviour.add, behaviour.delete)
            succeeded.append(path)
            for known in [p for p in self.levels if p[: len(path)] == path]:
                del self.levels[known]
        if succeeded:
            self.chain = tuple(p for p in self.chain if p not in succeeded)
        return succeeded

    # --- what the rest of the agent sees -------------------------------------------------

    def flatten(self, behaviours: Iterable[Behaviour]) -> list[Behaviour]:
        """The behaviours as one network, for the symbolic model (progress, look-ahead): a
        high-level H becomes H' with pre(H') = pre(H) ∪ its sub-goals' conditions and H's
        add and delete lists, and every behaviour of its sub-networks joins, named by its
        path ("Make Breakfast / Make Tea / Go to Teabag")."""
        out: list[Behaviour] = []
        for b in behaviours:
            if b.name in self.networks:
                out += _flattened(b, self.networks[b.name], (b.name,))
            else:
                out.append(b)
        return out

    def propositions(self, name: str) -> frozenset[str]:
        """Every proposition key the sub-networks under top-level `name` name."""
        if name not in self.networks:
            return frozenset()
        keys: set[str] = set()
        for _path, sub in _walk(self.networks[name], (name,)):
            keys.update(normalise(c) for c in sub.conditions)
            for b in sub.behaviours:
                keys |= b.pre_keys | b.add_keys | b.delete_keys
        return frozenset(keys)

    def view(self, path: Path, state: WorldState) -> dict[str, Any]:
        """The sub-network at `path` for the GUI and `GET /api/network`: its goals (with
        whether they hold), behaviour nodes (energy, selected, and `subnetwork` for a
        high-level one, recursively), the links of its members and whether it is running."""
        sub = self.network_at(path)
        level = self.levels.get(path, Level())
        behaviours, goals = self.members(path, state)
        taking = {b.name for b in behaviours}
        nodes: list[dict[str, Any]] = []
        for b in sub.behaviours:
            node: dict[str, Any] = {
                "id": b.name,
                "kind": "behaviour",
                "energy": level.energies.get(b.name, 0.0),
                "in_network": b.name in taking,
                "executable": b.is_executable(state),
                "selected": b.name == level.selected,
            }
            if b.name in sub.children:
                node["subnetwork"] = self.view((*path, b.name), state)
            nodes.append(node)
        return {
            "behaviour": path[-1],
            "path": list(path),
            "running": path in self.chain,
            "selected": level.selected,
            "goals": [
                {
                    "id": g.name,
                    "condition": g.condition,
                    "motivation": g.motivation,
                    "holds": normalise(g.condition) in state.keys,
                }
                for g in sub.goals
            ],
            "nodes": nodes,
            "links": [link.as_dict() for link in build_links(behaviours, goals, state)],
        }

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        return {
            "networks": [
                {"behaviour": behaviour_data(self.tops[n], None), "network": s.to_data()}
                for n, s in self.networks.items()
            ],
            "levels": [
                {
                    "path": list(p),
                    "activation": dict(level.activation),
                    "energies": dict(level.energies),
                    "selected": level.selected,
                    "intention": {
                        "behaviour": level.intention.behaviour,
                        "ok": level.intention.ok,
                        "moving": level.intention.moving,
                        "executable": sorted(level.intention.executable),
                    },
                }
                for p, level in self.levels.items()
            ],
            "chain": [list(p) for p in self.chain],
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        self.networks, self.tops, self.levels, self._managers = {}, {}, {}, {}
        for item in data.get("networks", ()):
            self.add(behaviour_from_data(item["behaviour"]), SubNetwork.from_data(item["network"]))
        for item in data.get("levels", ()):
            intention = item["intention"]
            self.levels[tuple(item["path"])] = Level(
                activation={k: float(v) for k, v in dict(item["activation"]).items()},
                energies={k: float(v) for k, v in dict(item["energies"]).items()},
                intention=Intention(
                    behaviour=intention["behaviour"],
                    ok=bool(intention["ok"]),
                    moving=bool(intention["moving"]),
                    executable=frozenset(intention["executable"]),
                ),
                selected=item.get("selected"),
            )
        self.chain = tuple(tuple(p) for p in data.get("chain", ()))


def advances(behaviour: Behaviour, state: WorldState) -> bool:
    """add(B) ⊄ S or del(B) ∩ S ≠ ∅: running it would change the state."""
    return bool(behaviour.add_keys - state.keys or behaviour.delete_keys & state.keys)


def fallback(decision: Decision, blocked: set[str], order: Sequence[str]) -> str | None:
    """The decision's selection, or, when it is blocked (or nothing reached θ), the most
    activated executable behaviour that is not blocked (commitment bonus included; ties go
    to a committed one, then the earlier in `order`, as in `selection.select`); None when
    there is none."""
    if decision.selected is not None and decision.selected not in blocked:
        return decision.selected
    names = (n for n in order if n in decision.executable and n not in blocked)
    ranked = competitors(names, decision.energy_dict, decision.committed, decision.bonus)
    return choose(ranked, float("-inf"))


def with_fallback(decision: Decision, selected: str | None) -> Decision:
    """The decision with another selection (its contributions were the blocked one's)."""
    if selected == decision.selected:
        return decision
    return replace(decision, selected=selected, contributions=())


def flatten_entries(entries: Iterable[Any]) -> list[Behaviour]:
    """Scenario or tag behaviour entries as one flat network (`Hierarchy.flatten`), for
    the omniscient planner; each high-level behaviour's success counts as one step."""
    out: list[Behaviour] = []
    for entry in entries:
        behaviour = _behaviour(entry)
        if entry.network is None:
            out.append(behaviour)
        else:
            network = SubNetwork.from_entry(entry.network)
            out += _flattened(behaviour, network, (behaviour.name,))
    return out


def _walk(sub: SubNetwork, path: Path) -> Iterator[tuple[Path, SubNetwork]]:
    stack = [(path, sub)]
    while stack:
        here, network = stack.pop()
        yield here, network
        stack.extend(((*here, n), child) for n, child in network.children.items())


def _flattened(behaviour: Behaviour, sub: SubNetwork, path: Path) -> list[Behaviour]:
    out = [
        Behaviour(
            PATH_SEPARATOR.join(path) if len(path) > 1 else behaviour.name,
            (*behaviour.preconditions, *sub.conditions),
            behaviour.add,
            behaviour.delete,
            None,
        )
    ]
    for b in sub.behaviours:
        here = (*path, b.name)
        if b.name in sub.children:
            out += _flattened(b, sub.children[b.name], here)
        else:
            out.append(replace_name(b, PATH_SEPARATOR.join(here)))
    return out


def replace_name(behaviour: Behaviour, name: str) -> Behaviour:
    return Behaviour(
        name, behaviour.preconditions, behaviour.add, behaviour.delete, behaviour.action
    )
