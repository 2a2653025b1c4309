"""The behaviour network: links → spreading → selection, one `Decision` per call.

`BehaviourNetwork.decide(state)` builds the active links of the state (or uses the
explicit links given), runs iterations of the chosen spreading strategy until an
executable behaviour reaches the threshold (lowering it by `threshold_decay` after each
fruitless iteration, §2.2.4.2.3), selects it, applies the reset policy and returns the
energies, the links and the selected behaviour's largest contributions. Activation is
carried over from one decision to the next.
"""

from __future__ import annotations

import random
from collections import defaultdict
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property, partial
from typing import TYPE_CHECKING, Any, TypeVar

from app.engine.links import Link, PropositionIndex, build_link_table, explicit_links
from app.engine.model import Behaviour, Goal, WorldState
from app.engine.options import Backend, MaesOptions, SelectionOptions
from app.engine.record import DecisionRecord, SpreadTrace, decision_record
from app.engine.selection import TIE_TOLERANCE, apply_reset, choose, commitment_bonus, select
from app.engine.spreading import MAES_FAMILY, get_spreader, strategy_options
from app.engine.view import Contributions, NetworkView, Parameters, Spreader, SpreadStep
from app.engine.vocabulary import LinkType, ResetPolicy, Strategy

if TYPE_CHECKING:
    from app.engine.arrays import LinkPool

__all__ = [
    "BehaviourNetwork",
    "Contribution",
    "Contributions",
    "Decision",
    "NetworkView",
    "Parameters",
    "SpreadStep",
    "Spreader",
]

T = TypeVar("T")


@dataclass(frozen=True)
class Contribution:
    """Energy a link brought to a behaviour during a decision (positive or negative)."""

    type: LinkType
    source: str
    amount: float

    def as_dict(self) -> dict[str, object]:
        return {"type": self.type.value, "source": self.source, "amount": self.amount}


class LazyTuple(Sequence[T]):
    """A tuple made on first use (equal to any sequence of the same items): a decision's
    links and contributions, which the numpy backend computes only when read."""

    __slots__ = ("_items", "_make")

    def __init__(self, make: Callable[[], tuple[T, ...]]) -> None:
        self._make: Callable[[], tuple[T, ...]] | None = make
        self._items: tuple[T, ...] = ()

    def _made(self) -> tuple[T, ...]:
        if self._make is not None:
            self._items, self._make = self._make(), None
        return self._items

    def __getitem__(self, index: Any) -> Any:
        return self._made()[index]

    def __len__(self) -> int:
        return len(self._made())

    def __iter__(self) -> Iterator[T]:
        return iter(self._made())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence):
            return NotImplemented
        return self._made() == tuple(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return repr(self._made())


@dataclass(frozen=True)
class Decision:
    """The outcome of one decision: who runs, everyone's energy, and why."""

    selected: str | None
    energies: Mapping[str, float]
    """Activation of every behaviour when the selection was made (before the reset), in
    the network's order: a dict, or for the numpy backend the activation array read by
    name (`arrays.ArrayActivation`, never written after it is made)."""
    links: Sequence[Link] = ()
    """Every active link of the decision's state, goal-annotated: a `LazyTuple` made when
    first read (the numpy backend spreads without link objects)."""
    executable: frozenset[str] = frozenset()
    threshold: float = 0.0
    """The threshold the selection was made at (after any lowering)."""
    iterations: int = 0
    contributions: Sequence[Contribution] = ()
    """The selected behaviour's largest energy contributions, largest magnitude first (a
    `LazyTuple`, ranked when first read)."""
    packet_totals: dict[str, float] | None = None
    committed: tuple[str, ...] = ()
    """Behaviours that competed with the commitment bonus (`options.commitment`)."""
    bonus: float = 0.0
    """The commitment bonus they had when the selection was made."""
    record: DecisionRecord | None = None
    """The full account (`app.engine.record`), when `decide` was asked for it."""

    @cached_property
    def energy_dict(self) -> dict[str, float]:
        """`energies` as a dict, made on first read (`energy_dict`)."""
        return energy_dict(self.energies)

    def as_dict(self) -> dict[str, object]:
        return {
            "selected": self.selected,
            "energies": dict(self.energy_dict),
            "executable": sorted(self.executable),
            "threshold": self.threshold,
            "iterations": self.iterations,
            "contributions": [c.as_dict() for c in self.contributions],
            "packet_totals": self.packet_totals,
            "links": [link.as_dict() for link in self.links],
        }


class BehaviourNetwork:
    """A behaviour network with a spreading strategy, carrying activation between decisions."""

    def __init__(
        self,
        behaviours: Sequence[Behaviour],
        goals: Sequence[Goal],
        *,
        strategy: Strategy | str = Strategy.MAES,
        params: Parameters | None = None,
        options: Mapping[str, Any] | None = None,
        links: Iterable[tuple[LinkType, str, str]] | None = None,
        seed: int = 0,
        contribution_count: int = 5,
    ) -> None:
        self.behaviours = tuple(behaviours)
        names = [b.name for b in self.behaviours]
        if len(set(names)) != len(names):
            raise ValueError("behaviour names must be unique")
        self.goals = tuple(goals)
        self.strategy = Strategy(strategy)
        self.params = params or Parameters()
        self.options: dict[str, Any] = dict(options or {})
        self.selection = SelectionOptions.of(self.options)
        self.spread_options: Any = strategy_options(self.strategy, self.options)
        """What the spreader takes: `MaesOptions` for the Maes family, else the mapping."""
        self.explicit = explicit_links(links) if links is not None else None
        self.rng = random.Random(seed)
        self.contribution_count = contribution_count
        self.activation: Mapping[str, float] = {}
        """Carried over between decisions; an `arrays.ArrayActivation` on the numpy backend."""
        self._spread = get_spreader(self.strategy)
        self._pool: LinkPool | None = None

    @property
    def reset_policy(self) -> ResetPolicy:
        return self.selection.reset

    @property
    def uses_arrays(self) -> bool:
        """Whether decisions spread on `arrays.LinkPool` (Maes family, backend numpy)."""
        opts = self.spread_options
        return (
            self.strategy in MAES_FAMILY
            and isinstance(opts, MaesOptions)
            and opts.backend is Backend.NUMPY
        )

    def view(self, state: WorldState) -> NetworkView:
        """The indexed network of `state`: explicit links if given, else the active links.

        Built from lists, the state-independent part is made once per behaviour set and
        shared (`PropositionIndex.shared`, or `arrays.LinkPool.shared` for the numpy
        backend, which makes link objects only when something reads them).
        """
        if self.explicit is not None:
            return NetworkView.build(
                self.behaviours, self.goals, state, self.explicit, self.selection.executable
            )
        behaviours, goals = self.behaviours, self.goals

        def link_source() -> tuple[tuple[Link, ...], Any]:
            index = PropositionIndex.shared(behaviours)
            return build_link_table(behaviours, goals, state, index)

        if self.uses_arrays:
            from app.engine.arrays import LinkPool

            pool = self._pool
            if pool is None or pool.behaviours is not behaviours:
                pool = self._pool = LinkPool.shared(behaviours)
            active = pool.activate(state)
            return NetworkView(
                behaviours=pool.by_name,
                goals={g.name: g for g in goals},
                state=state,
                executable=active.executable_names(),
                order=pool.names,
                link_source=link_source,
                arrays=active,
            )
        links, table = link_source()
        return NetworkView.build(behaviours, goals, state, links, table=table)

    def spread(self, state: WorldState, iterations: int) -> dict[str, float]:
        """Energies after `iterations` of spreading, selecting and executing nothing."""
        view = self.view(state)
        for _ in range(iterations):
            step = self._spread(view, self.activation, self.params, self.spread_options, self.rng)
            self.activation = step.activation
        return {name: self.activation.get(name, 0.0) for name in self._node_names(view)}

    def decide(
        self,
        state: WorldState,
        *,
        committed: Collection[str] = (),
        forbidden: Collection[str] = (),
        forced: str | None = None,
        record: bool = False,
    ) -> Decision:
        """Spread until an executable behaviour reaches the threshold, then select it.

        `committed` names the behaviours that get the commitment bonus of
        `options.commitment` (see `app.engine.selection`); without the option it is ignored.
        With `record` the decision carries its `DecisionRecord` (every behaviour's parts,
        runner-up, margin, reason, the iterations); without it nothing extra is kept.
        A person's control (`app.agent.control`): `forbidden` behaviours are not executable
        for the selection (they spread as before); a `forced` behaviour that is executable
        (and not forbidden) is selected after the first iteration, whatever its energy.
        """
        view = self.view(state)
        strength = self.selection.commitment
        banned = frozenset(forbidden)
        committed = tuple(n for n in committed if n in view.executable and n not in banned)
        if forced is not None and (forced not in view.executable or forced in banned):
            forced = None
        bonus = 0.0
        threshold = self.params.theta
        history: list[Contributions] = []
        selected: str | None = None
        packet_totals: dict[str, float] | None = None
        iterations = 0
        start = self.activation
        trace: list[SpreadTrace] | None = [] if record else None
        for iterations in range(1, self.params.max_iterations + 1):  # noqa: B007
            if iterations > 1:
                threshold *= 1.0 - self.params.threshold_decay
            step = self._spread(view, self.activation, self.params, self.spread_options, self.rng)
            self.activation = step.activation
            packet_totals = step.packet_totals
            history.append(step.contributions)
            if forced is not None:
                bonus, selected = 0.0, forced
            else:
                bonus, selected = self._select(view, threshold, committed, strength, banned)
            if trace is not None:
                trace.append(SpreadTrace(step.contributions, step.activation, threshold, selected))
            if selected is not None:
                break
        energies = self._energies(view)
        explained = None
        if trace is not None:
            energies = energy_dict(energies)
            explained = decision_record(
                order=view.order,
                energies=energies,
                executable=view.executable,
                committed=committed,
                bonus=bonus,
                start=start,
                trace=trace,
                selected=selected,
                forced=forced,
                banned=banned,
            )
        contributions: Sequence[Contribution] = ()
        if selected is not None:
            contributions = LazyTuple(
                partial(_largest_contributions, history, selected, self.contribution_count)
            )
            self.activation = self._reset(selected, view)
        return Decision(
            selected=selected,
            energies=energies,
            links=LazyTuple(lambda: view.links),
            executable=view.executable,
            threshold=threshold,
            iterations=iterations,
            contributions=contributions,
            packet_totals=packet_totals,
            committed=committed if bonus else (),
            bonus=bonus,
            record=explained,
        )

    def _select(
        self,
        view: NetworkView,
        threshold: float,
        committed: tuple[str, ...],
        strength: float,
        banned: frozenset[str] = frozenset(),
    ) -> tuple[float, str | None]:
        """The commitment bonus and the selected behaviour (`selection`), on arrays when
        the view has them; `banned` behaviours are never selected."""
        active = view.arrays
        if active is None:
            bonus = commitment_bonus(view, self.activation, committed, strength)
            return bonus, select(view, self.activation, threshold, committed, bonus, banned=banned)
        from app.engine.arrays import best_executable, candidates, largest_executable

        bonus = (
            strength * largest_executable(active, self.activation)
            if strength > 0 and committed
            else 0.0
        )
        if not bonus and not banned:
            return 0.0, best_executable(active, self.activation, threshold, tolerance=TIE_TOLERANCE)
        found = candidates(
            active,
            self.activation,
            threshold,
            committed=committed,
            bonus=bonus,
            tolerance=TIE_TOLERANCE,
        )
        if banned:
            found = [(name, energy) for name, energy in found if name not in banned]
        return bonus, choose(found, threshold)

    def _energies(self, view: NetworkView) -> Mapping[str, float]:
        if view.arrays is not None:
            from app.engine.arrays import ArrayActivation

            if isinstance(self.activation, ArrayActivation):
                return self.activation
        return {name: self.activation.get(name, 0.0) for name in view.order}

    def _reset(self, selected: str, view: NetworkView) -> Mapping[str, float]:
        activation, policy = self.activation, self.reset_policy
        if view.arrays is None:
            return apply_reset(policy, activation, selected)
        from app.engine.arrays import ArrayActivation

        if not isinstance(activation, ArrayActivation):
            return apply_reset(policy, activation, selected)
        if policy is ResetPolicy.ZERO:
            return activation.with_value(selected, 0.0)
        if policy is ResetPolicy.ALL:
            return activation.filled(0.0)
        if policy is ResetPolicy.MEAN:
            return activation.with_value(selected, float(activation.array.mean()))
        return activation

    def _node_names(self, view: NetworkView) -> list[str]:
        names = list(view.order)
        if not view.explicit:
            return names  # links made from lists join behaviours only
        seen = set(names)
        for link in view.links:
            for node in (link.source, link.target):
                if (
                    node not in seen
                    and node not in view.goals
                    and link.type
                    in (
                        LinkType.PREDECESSOR,
                        LinkType.SUCCESSOR,
                        LinkType.CONFLICTOR,
                        LinkType.GOAL,
                    )
                ):
                    seen.add(node)
                    names.append(node)
        return names


def _largest_contributions(
    history: Sequence[Contributions], selected: str, count: int
) -> tuple[Contribution, ...]:
    """The `count` largest of what each link brought `selected`, summed over the decision's
    iterations; largest magnitude first, ties by (type, source)."""
    totals: dict[tuple[LinkType, str], float] = defaultdict(float)
    for contributions_of_step in history:
        for key, amount in contributions_of_step.get(selected, {}).items():
            totals[key] += amount
    ranked = sorted(totals.items(), key=lambda kv: (-abs(kv[1]), kv[0]))
    return tuple(Contribution(t, s, a) for (t, s), a in ranked[:count])


def energy_dict(energies: Mapping[str, float]) -> dict[str, float]:
    """name → energy as a dict: for the numpy backend's activation one pass over the
    array (`arrays.ArrayActivation.as_dict`), not one look-up per name."""
    from app.engine.arrays import ArrayActivation

    if isinstance(energies, ArrayActivation):
        return energies.as_dict()
    return dict(energies)
