"""The decision record: why the selected behaviour won, and where every energy came from.

`BehaviourNetwork.decide(state, record=True)` keeps what each spreading iteration did
and `decision_record` turns it into a `DecisionRecord`: for every behaviour its energy,
whether it was executable, its commitment bonus and its energy split by source
(`parts`), the threshold the selection was made at, the winner, the runner-up, the
margin between them and the reason the winner won.

**Parts add up to the energy exactly.** A behaviour's parts are accumulated through the
iterations of the decision, one running account per source:

- it starts with ``carried_over`` = the activation the decision began with (what the
  previous decision left after its reset, plus any look-ahead bonus the agent added);
- each iteration adds what the links brought it, by link type (``goal``,
  ``protected_goal``, ``environment``, ``predecessor``, ``successor``, ``conflictor``:
  the strategy's own contributions, so conflictor amounts are negative);
- whatever else changed its energy in that iteration (normalisation to mean π,
  clamping, energy it sent on along its own links in ``sequential``/``packets``) is
  applied to its whole account in proportion: with p the account after the inputs and
  a(t) its new energy, every part is multiplied by s = a(t) / Σp.  Energy a behaviour
  sends away thus takes from each source its share, and normalisation scales every
  source alike;
- when that scaling is impossible or unsound (Σp = 0, s < 0, or s so large that
  rounding would dominate, s > `MAX_SCALE`), the difference a(t) − Σp is booked as
  ``normalisation`` instead.

So Σ parts = a(t) after every iteration, up to float rounding (tests/engine/
test_record.py checks ≤ 1e-9 on random networks of every strategy and backend).

**Reason** (`Reason`): ``none`` when nothing was selected; ``only_executable`` when the
winner was the one executable behaviour; ``commitment`` when without the commitment
bonus another behaviour (or none) would have been selected; ``tie_break`` when the
runner-up's competing energy is within `selection.TIE_TOLERANCE` (the earlier declared
wins); otherwise ``most_energy``. The runner-up is the executable behaviour with the
highest competing energy (energy plus bonus) after the winner, and the margin is the
winner's competing energy minus the runner-up's.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum

from app.engine.selection import TIE_TOLERANCE, choose, committed_energy
from app.engine.vocabulary import LinkType

PART_NAMES: tuple[str, ...] = (
    LinkType.GOAL.value,
    LinkType.PROTECTED_GOAL.value,
    LinkType.ENVIRONMENT.value,
    LinkType.PREDECESSOR.value,
    LinkType.SUCCESSOR.value,
    LinkType.CONFLICTOR.value,
    "carried_over",
    "normalisation",
)
"""The sources of `BehaviourRecord.parts`, in this order."""

_CARRIED = PART_NAMES.index("carried_over")
_NORMALISATION = PART_NAMES.index("normalisation")
_SLOT = {LinkType(name): i for i, name in enumerate(PART_NAMES[:_CARRIED])}

MAX_SCALE = 1e6
"""Largest proportional scaling applied to an account (beyond it the change is booked as
``normalisation``, so that cancelling parts are not blown up into rounding noise)."""


class Reason(StrEnum):
    """Why the selected behaviour won (module docstring)."""

    MOST_ENERGY = "most_energy"
    COMMITMENT = "commitment"
    TIE_BREAK = "tie_break"
    ONLY_EXECUTABLE = "only_executable"
    FORCED = "forced"
    """A person forced it (`app.agent.control`), whatever its energy."""
    NONE = "none"


@dataclass(frozen=True)
class BehaviourRecord:
    """One behaviour at the selection: energy, executable, bonus and the energy's parts."""

    name: str
    energy: float
    executable: bool
    bonus: float
    parts: dict[str, float]

    def as_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "energy": self.energy,
            "executable": self.executable,
            "bonus": self.bonus,
            "parts": dict(self.parts),
        }


@dataclass(frozen=True)
class IterationRecord:
    """The energies after one spreading iteration and the threshold they were compared with."""

    iteration: int
    threshold: float
    energies: dict[str, float]
    selected: str | None
    """What would be selected at this iteration (None: spreading went on)."""

    def as_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "threshold": self.threshold,
            "energies": dict(self.energies),
            "selected": self.selected,
        }


@dataclass(frozen=True)
class DecisionRecord:
    """The full account of one decision (module docstring)."""

    selected: str | None
    runner_up: str | None
    margin: float | None
    reason: Reason
    threshold: float
    iterations: int
    behaviours: tuple[BehaviourRecord, ...]
    steps: tuple[IterationRecord, ...] = ()
    """Iteration by iteration, up to the one that selected."""

    def as_dict(self, *, steps: bool = False) -> dict[str, object]:
        """JSON-ready; the iterations only with `steps`."""
        out: dict[str, object] = {
            "selected": self.selected,
            "runner_up": self.runner_up,
            "margin": self.margin,
            "reason": self.reason.value,
            "threshold": self.threshold,
            "iterations": self.iterations,
            "behaviours": [b.as_dict() for b in self.behaviours],
        }
        if steps:
            out["steps"] = [s.as_dict() for s in self.steps]
        return out


Incoming = Mapping[str, Mapping[tuple[LinkType, str], float]]


@dataclass(frozen=True)
class SpreadTrace:
    """What one iteration did, as `decide` keeps it for the record."""

    contributions: Incoming
    activation: Mapping[str, float]
    threshold: float
    selected: str | None


def account(
    name: str, start: Mapping[str, float], trace: Sequence[SpreadTrace]
) -> dict[str, float]:
    """The parts of `name`'s energy after the traced iterations (module docstring)."""
    parts = [0.0] * len(PART_NAMES)
    parts[_CARRIED] = float(start.get(name, 0.0))
    for step in trace:
        incoming = step.contributions.get(name)
        if incoming:
            for (link_type, _source), amount in incoming.items():
                parts[_SLOT[link_type]] += amount
        new = float(step.activation.get(name, 0.0))
        before = sum(parts)
        if new == before:
            continue
        scale = new / before if before != 0.0 else -1.0
        if 0.0 <= scale <= MAX_SCALE:
            parts = [p * scale for p in parts]
        else:
            parts[_NORMALISATION] += new - before
    return dict(zip(PART_NAMES, parts, strict=True))


def decision_record(
    *,
    order: Sequence[str],
    energies: Mapping[str, float],
    executable: Collection[str],
    committed: Collection[str],
    bonus: float,
    start: Mapping[str, float],
    trace: Sequence[SpreadTrace],
    selected: str | None,
    forced: str | None = None,
    banned: Collection[str] = (),
) -> DecisionRecord:
    """The `DecisionRecord` of a decision that kept its `trace` (`BehaviourNetwork.decide`).

    `order` is the behaviours in declaration order, `energies` their energies at the
    selection, `start` the activation the decision began with. `forced` and `banned` are a
    person's control: a forbidden behaviour does not compete (it is no runner-up).
    """
    for step in trace:
        len(step.contributions)  # a ledger groups its entries once, not once per behaviour
    threshold = trace[-1].threshold if trace else 0.0
    behaviours = tuple(
        BehaviourRecord(
            name=name,
            energy=float(energies.get(name, 0.0)),
            executable=name in executable,
            bonus=_lift(float(energies.get(name, 0.0)), bonus)
            if bonus and name in committed
            else 0.0,
            parts=account(name, start, trace),
        )
        for name in order
    )
    competing = [
        (b.name, b.energy + b.bonus) for b in behaviours if b.executable and b.name not in banned
    ]
    runner_up, margin = _runner_up(competing, selected)
    reason = (
        Reason.FORCED
        if forced is not None and selected == forced
        else _reason(
            behaviours=behaviours,
            competing=competing,
            selected=selected,
            threshold=threshold,
            runner_up=runner_up,
            margin=margin,
        )
    )
    steps = tuple(
        IterationRecord(
            iteration=k,
            threshold=step.threshold,
            energies={name: float(step.activation.get(name, 0.0)) for name in order},
            selected=step.selected,
        )
        for k, step in enumerate(trace, start=1)
    )
    return DecisionRecord(
        selected=selected,
        runner_up=runner_up,
        margin=margin,
        reason=reason,
        threshold=threshold,
        iterations=len(trace),
        behaviours=behaviours,
        steps=steps,
    )


def _lift(energy: float, bonus: float) -> float:
    """A committed behaviour's bonus as it competed: ã(b) − a(b) = bonus + max(−a(b), 0)."""
    return committed_energy(energy, bonus) - energy


def _runner_up(
    competing: Sequence[tuple[str, float]], selected: str | None
) -> tuple[str | None, float | None]:
    """The best executable competitor after the winner (declaration order on ties)."""
    if selected is None:
        return None, None
    mine = next((e for n, e in competing if n == selected), None)
    best: tuple[str, float] | None = None
    for name, energy in competing:
        if name != selected and (best is None or energy > best[1] + TIE_TOLERANCE):
            best = (name, energy)
    if best is None or mine is None:
        return None, None
    return best[0], mine - best[1]


def _reason(
    *,
    behaviours: Sequence[BehaviourRecord],
    competing: Sequence[tuple[str, float]],
    selected: str | None,
    threshold: float,
    runner_up: str | None,
    margin: float | None,
) -> Reason:
    if selected is None:
        return Reason.NONE
    if len(competing) == 1:
        return Reason.ONLY_EXECUTABLE
    if any(b.bonus for b in behaviours):
        plain = choose(((b.name, b.energy) for b in behaviours if b.executable), threshold)
        if plain != selected:
            return Reason.COMMITMENT
    if runner_up is not None and margin is not None and margin <= TIE_TOLERANCE:
        return Reason.TIE_BREAK
    return Reason.MOST_ENERGY
