"""The `sequential` strategy: behaviours fire one after another and move energy (§4.3).

One iteration: the environment gives its input first, then the nodes fire in the firing
order (`transfer.firing_order`: fixed, seeded random or depth-first). A goal that fires
injects γ·m/N along each of its goal links (eq. (6)). A behaviour that fires with energy α
sends, for each link type in ``options.link_order`` (default predecessor, successor,
conflictor), I = w·½(α + α/MAX(M, G)) split equally over its outputs of that type
(eq. (4) and (8), w = 1; successor w = φ/γ; conflictor eq. (5), w = δ/γ), where α is its
energy at that moment. Along predecessor and successor links the energy moves: the sender
loses what the receivers gain, so excitatory transfer conserves energy (the rows of
tables 4-1 to 4-4 grow by exactly the 52 the goals inject per iteration). Along conflictor
links the receivers lose I and the sender keeps its energy (inhibition, not transfer).

A behaviour fires with whatever it holds when its turn comes, whether or not it has
received all of its inputs; this is the flaw §4.3 demonstrates: the result depends on
the order (tables 4-1 to 4-4) and energy piles up in loops. Energy is carried over from
one iteration to the next.

Divergence from the thesis: the caption of table 4-3 gives the order
G1, G2, B1, B2, B3, B4, B6, B8, B5, but only B8, B6, B5 reproduces every column of the
table (shared/reference/thesis-tables.md); the golden test uses the corrected order.
"""

from __future__ import annotations

import random
from collections.abc import Mapping
from typing import Any

from app.engine.spreading.transfer import Ledger, firing_order, transfer_plan
from app.engine.view import NetworkView, Parameters, SpreadStep
from app.engine.vocabulary import LinkType

_CONFLICTOR = LinkType.CONFLICTOR


def spread_sequential(
    view: NetworkView,
    activation: Mapping[str, float],
    params: Parameters,
    options: Mapping[str, Any],
    rng: random.Random,
) -> SpreadStep:
    """One iteration of sequential energy transfer (§4.3, eq. (4)–(8)).

    Environment input first, then in firing order: a goal adds γ·m/N to each target;
    a behaviour with energy α sends w·½(α + α/MAX(M, G)) over each link type in turn,
    split equally, losing it along predecessor/successor links and keeping it along
    conflictor links. Only positive energy is sent.
    """
    plan = transfer_plan(view, params, options)
    energy: dict[str, float] = {
        name: activation.get(name, 0.0) for name in plan.topology.behaviours
    }
    ledger = Ledger()
    record = ledger.entries.append
    goal_names = set(plan.topology.goals)
    inputs = plan.inputs

    for source, parts in inputs.items():
        if source not in goal_names:
            for link_type, src, target, amount in parts:
                energy[target] += amount
                record((target, link_type, src, amount))

    sends = plan.sends
    for node in firing_order(view, options, rng):
        if node in goal_names:
            for link_type, src, target, amount in inputs.get(node, ()):
                energy[target] += amount
                record((target, link_type, src, amount))
            continue
        for link_type, targets, fraction in sends.get(node, ()):
            alpha = energy[node]
            if alpha <= 0.0:
                break
            share = fraction * alpha / len(targets)
            if link_type is _CONFLICTOR:
                for target in targets:
                    energy[target] -= share
                    record((target, link_type, node, -share))
            else:
                for target in targets:
                    energy[target] += share
                    record((target, link_type, node, share))
                energy[node] = alpha - share * len(targets)

    return SpreadStep(activation=energy, contributions=ledger)
