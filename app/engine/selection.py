"""Action selection (§2.2.4.2.3) and the reset policies of §2.2.4.5.

A behaviour is selectable when it is executable (every precondition true) and its
activation is at or above the threshold; the most activated one wins. Ties (within
1e-9) go to the behaviour declared first, so a scenario's order of behaviours is its
documented tie-break.

Extension, off by default (`options.commitment` = κ ≥ 0; thesis §4.3.3.4, "add additional
motivation to goals / behaviours that the agent is currently performing", and §6.3.2):
the behaviours the caller names as *committed* (the agent's current intention, chosen
by `app.agent`) compete with a bonus for selection only,

    ã(b) = max(a(b), 0) + κ · max_{x executable} |a(x)|   for committed b,
    ã(x) = a(x) otherwise,

and the threshold is compared with ã; a committed behaviour scans first, so a tie with a
competitor goes to it. The bonus is relative to the network's own energy scale, so κ
means the same whatever the parameters: with κ ≥ 1 a committed behaviour is kept against
any competitor, with κ < 1 a competitor that leads it by more than κ times the largest
energy still takes over. Activation itself is not changed.

Why the floor at 0: the behaviour committed to after a walk is the step the walk was for
(Pick up X after Go to X), and Maes' conflictor links inhibit exactly that step, since
it deletes what its siblings need (Hand Empty: the Go to of every other object, the very
walk just finished). Without the floor the step arrives with a(b) < 0, the bonus falls
short, another walk wins, and the robot shuttles between two objects for ever (measured:
a fence to sand and then paint, packets with dbn-cake's block, 6 of 20 seeds succeeded;
`tests/worlds/fence-sand-paint.json`).
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping

from app.engine.view import NetworkView
from app.engine.vocabulary import ResetPolicy

TIE_TOLERANCE = 1e-9


def commitment_bonus(
    view: NetworkView,
    activation: Mapping[str, float],
    committed: Collection[str],
    strength: float,
) -> float:
    """κ · max over executable x of |a(x)|; 0 when nothing executable is committed."""
    if strength <= 0 or not any(name in view.executable for name in committed):
        return 0.0
    scale = max((abs(activation.get(name, 0.0)) for name in view.executable), default=0.0)
    return strength * scale


def select(
    view: NetworkView,
    activation: Mapping[str, float],
    threshold: float,
    committed: Collection[str] = (),
    bonus: float = 0.0,
    *,
    banned: Collection[str] = (),
) -> str | None:
    """The executable behaviour with the highest activation ≥ threshold, or None.

    Committed behaviours compete with `bonus` added (see the module docstring); `banned`
    ones (forbidden by a person, `app.agent.control`) do not compete.
    """
    competing = (n for n in view.order if n in view.executable and n not in banned)
    return choose(competitors(competing, activation, committed, bonus), threshold)


def competitors(
    names: Iterable[str],
    energies: Mapping[str, float],
    committed: Collection[str],
    bonus: float,
) -> list[tuple[str, float]]:
    """(name, ã) of `names` in the order `choose` scans them: the committed ones first
    (when there is a bonus), then the others, each in the order given."""
    get = energies.get
    names = list(names)
    if not bonus:
        return [(name, get(name, 0.0)) for name in names]
    first = [(n, committed_energy(get(n, 0.0), bonus)) for n in names if n in committed]
    return first + [(n, get(n, 0.0)) for n in names if n not in committed]


def committed_energy(energy: float, bonus: float) -> float:
    """ã(b) = max(a(b), 0) + bonus of a committed behaviour (module docstring)."""
    return max(energy, 0.0) + bonus


def choose(competitors: Iterable[tuple[str, float]], threshold: float) -> str | None:
    """The first of (name, energy) in declaration order with the highest energy ≥ θ.

    Energies within `TIE_TOLERANCE` of each other tie, and a tie goes to the earlier.
    """
    best: str | None = None
    best_energy = float("-inf")
    for name, energy in competitors:
        if energy + TIE_TOLERANCE < threshold:
            continue
        if energy > best_energy + TIE_TOLERANCE:
            best, best_energy = name, energy
    return best


def apply_reset(
    policy: ResetPolicy, activation: Mapping[str, float], selected: str
) -> dict[str, float]:
    """Activation after `selected` runs.

    zero: a(selected) = 0 (Maes); all: every a = 0; mean: a(selected) = mean(a);
    none: unchanged.
    """
    out = dict(activation)
    if policy is ResetPolicy.ZERO:
        out[selected] = 0.0
    elif policy is ResetPolicy.ALL:
        out = dict.fromkeys(out, 0.0)
    elif policy is ResetPolicy.MEAN:
        out[selected] = sum(out.values()) / len(out) if out else 0.0
    return out
