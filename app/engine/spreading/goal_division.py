"""The thesis' goal-aware division rule, MAX(M, G) (§4.1, eq. (4) and (5)).

Maes' algorithm (`app.engine.spreading.maes`) with Tyrrell's rule in which the
predecessor and conflictor inputs divide by MAX(M, G) instead of M
(`options.GOAL_DIVISION_RULE`):

    I_P = ½(α + α/MAX(M, G))                   eq. (4)
    I_C = ½(α·δ/γ + α/MAX(M, G) · δ/γ)         eq. (5)

G is the number of goals a behaviour can achieve, read from the goal annotation of the
links (figure 4-4). Option ``goal_count``: "acyclic" (default, `links.acyclic_goal_counts`:
goal membership is not carried around loops, as tables 4-1 to 4-5 require) or "full"
(`links.goals_by_behaviour`: every goal reachable along predecessor links). As in the
thesis, N is not divided by (§4.1: "the use of the number of output (N) has been
removed"); the other families keep Tyrrell's choices (table 2-1), and every division
option of `maes` applies.

Divergence, deliberate: in this synchronous algorithm M is the receiving behaviour's
number of inputs of that type (as in Maes and Tyrrell), so G is taken for the same
behaviour, the receiver, and MAX(M, G) compares two counts of one node. The thesis'
energy-transfer model of §4.3 (strategies `sequential` and `packets`) applies the rule
to the sending node instead, where the sender keeps what it does not send.

One iteration: environment φ/M, goal γ·m, protected goal −δ·m, successor α·(φ/γ)/M,
predecessor ½(α + α/MAX(M, G)), conflictor −½(α·δ/γ + α/MAX(M, G)·δ/γ), G of the
receiving behaviour; then normalised to mean π.
"""

from __future__ import annotations

from app.engine.options import GOAL_DIVISION_RULE
from app.engine.spreading.maes import RuleSpreader

spread_goal_division = RuleSpreader(GOAL_DIVISION_RULE)
