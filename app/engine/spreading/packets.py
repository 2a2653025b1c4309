"""The `packets` strategy: energy travels in data packets that remember their path (§4.3.1).

A packet carries its energy, its source, its target and the list of nodes it has visited
(figure 4-12). Each node keeps its own energy and the packets it has received; its total
energy, the one selection uses, is the sum of both.

One iteration:
1. External input (eq. (6), (7)): goals and true preconditions add to their targets' own
   energy (`transfer.external_inputs`).
2. For each link type in ``options.link_order`` (default predecessor, successor,
   conflictor; experiment 2 uses successor, predecessor, conflictor):
   - predecessor and successor: every behaviour with outputs of that type puts
     I = f·α of its energy into packets, split equally over those outputs, and loses it,
     with f = w·½(1 + 1/MAX(M, G)) (eq. (4)/(8); w = 1, successor w = φ/γ) and α its own
     energy, or, with ``options.merge: true``, its own energy merged with the packets it
     holds ("merge received packets before sending", §4.3.3.2). A packet arriving at a node
     leaves (1 − f) of its energy there and travels on with f, split equally over that
     node's outputs of the same type, but never to a node already in its visited list, so
     it can never return energy to where it came from and loops are tolerated. A packet
     with nowhere left to go stops and leaves all its energy at the node it is in;
   - conflictor: every behaviour inhibits its conflictors by f·α split equally
     (eq. (5), w = δ/γ) and keeps its own energy; the inhibition does not travel on.
3. The packets each node holds merge into its energy, which carries over to the next
   iteration.

Every sender's amount is taken from the energies at the start of its phase, so the
result does not depend on the order in which behaviours send (§4.3.3.1: "the results
remained constant" for random orders); the firing options of `transfer.firing_order`
only change the order of the work.

Interpretation the published tables require (shared/reference/thesis-tables.md):
conflictor inhibition is proportional to the sender's total energy (own energy plus the
packets it holds) even without merging, because inhibition moves no energy; in table
4-14 Add Mix to Tin holds only received successor packets (12) and inhibits each
ingredient by 3. Successor sending without merging uses own energy only: Mix's 8 in
table 4-14 is ⅔ of the ingredients' own 6, not of 6 plus the 3.9 they received.

Work bound: the number of packets grows with the number of simple paths, which can be
exponential. Two documented caps keep an iteration bounded, both conserving energy
(a stopped packet leaves its energy where it is): ``options.max_packet_hops`` (default
20 000 onward packet moves per iteration; packets travel breadth-first, so the cap cuts
the longest journeys first, and only then does the order of the work matter) and
``options.min_packet_energy`` (default 1e-6; smaller packets stop where they are). Every
sender's first move is always made, so an iteration costs O(L + H) for L links and the
cap H. The chapter-4 networks stay far below the cap (figure 4-8 needs 9 onward moves per
iteration, bake-cake 5).
"""

from __future__ import annotations

import random
from collections.abc import Mapping
from typing import Any

from app.engine.spreading.transfer import Ledger, firing_order, transfer_plan
from app.engine.view import NetworkView, Parameters, SpreadStep
from app.engine.vocabulary import LinkType

DEFAULT_MAX_PACKET_HOPS = 20_000
DEFAULT_MIN_PACKET_ENERGY = 1e-6

Packet = tuple[str, float, tuple[str, ...]]
"""(node it is at, energy, visited nodes: source first, this node last)."""


def spread_packets(
    view: NetworkView,
    activation: Mapping[str, float],
    params: Parameters,
    options: Mapping[str, Any],
    rng: random.Random,
) -> SpreadStep:
    """One iteration of the data-packet approach (§4.3.1, §4.3.3).

    own(B) += inputs; per link type: packets of f·α(B) leave B, each node a packet
    reaches keeps (1 − f)·e and forwards f·e to unvisited next nodes (eq. (4), (8));
    conflictors subtract f·total(B) (eq. (5)). Returns total = own + held packets as the
    activation and the held packets' energy as `packet_totals`.
    """
    plan = transfer_plan(view, params, options)
    names = plan.topology.behaviours
    own: dict[str, float] = {name: activation.get(name, 0.0) for name in names}
    held: dict[str, float] = dict.fromkeys(names, 0.0)
    ledger = Ledger()
    record = ledger.entries.append
    merge = bool(options.get("merge", False))
    max_hops = int(options.get("max_packet_hops", DEFAULT_MAX_PACKET_HOPS))
    min_energy = float(options.get("min_packet_energy", DEFAULT_MIN_PACKET_ENERGY))
    if max_hops < 0 or min_energy < 0:
        raise ValueError("options.max_packet_hops and options.min_packet_energy must be >= 0")

    for parts in plan.inputs.values():
        for link_type, source, target, amount in parts:
            own[target] += amount
            record((target, link_type, source, amount))

    order = [n for n in firing_order(view, options, rng) if n in own]
    budget = max_hops
    for link_type in plan.link_order:
        targets_of = plan.targets[link_type]
        fraction_of = plan.fractions[link_type]
        senders = [n for n in order if n in targets_of]
        if link_type is LinkType.CONFLICTOR:
            totals = {n: own[n] + held[n] for n in senders}
            for node in senders:
                alpha = totals[node]
                if alpha <= 0.0:
                    continue
                targets = targets_of[node]
                share = fraction_of[node] * alpha / len(targets)
                for target in targets:
                    held[target] -= share
                    record((target, link_type, node, -share))
            continue
        if merge:
            for name in names:
                own[name] += held[name]
                held[name] = 0.0
        frontier: list[Packet] = []
        for node in senders:
            alpha = own[node]
            if alpha <= 0.0:
                continue
            targets = targets_of[node]
            sent = fraction_of[node] * alpha
            own[node] = alpha - sent
            share = sent / len(targets)
            frontier.extend((target, share, (node, target)) for target in targets)
        while frontier:
            arrived: list[Packet] = []
            for node, energy, visited in frontier:
                previous = visited[-2]
                outs = targets_of.get(node)
                onward = [t for t in outs if t not in visited] if outs else None
                if not onward or abs(energy) < min_energy or budget < len(onward):
                    held[node] += energy
                    record((node, link_type, previous, energy))
                    continue
                budget -= len(onward)
                forwarded = fraction_of[node] * energy
                held[node] += energy - forwarded
                record((node, link_type, previous, energy - forwarded))
                share = forwarded / len(onward)
                arrived.extend((target, share, (*visited, target)) for target in onward)
            frontier = arrived

    total = {name: own[name] + held[name] for name in names}
    return SpreadStep(activation=total, contributions=ledger, packet_totals=held)
