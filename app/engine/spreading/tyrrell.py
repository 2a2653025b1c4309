"""Tyrrell's averaged division rule (§2.2.4.2.4, eq. (2) and (3), table 2-1; Tyrrell 1994).

Maes' algorithm (`app.engine.spreading.maes`) with Tyrrell's division rule
(`options.TYRRELL_RULE`): no division by N, division by M for successor and environment
links, none for goal and protected-goal links, and for predecessor and conflictor links
the average of the input with and without division by M:

    I_P = ½(α + α/M)                    eq. (2)
    I_C = ½(α·δ/γ + α/M · δ/γ)          eq. (3)

so one iteration is: environment φ/M, goal γ·m, protected goal −δ·m, successor
α·(φ/γ)/M, predecessor ½(α + α/M), conflictor −½(α·δ/γ + α/M·δ/γ); then normalised to
mean π. The other variants of table 2-1 are options of the same names as in `maes`:
``divide_by_n`` (true/false) and ``divide_by_m_environment``, ``divide_by_m_goal``,
``divide_by_m_predecessor`` ("on", "off" or "average"), plus every other option of
`maes`.
"""

from __future__ import annotations

from app.engine.options import TYRRELL_RULE
from app.engine.spreading.maes import RuleSpreader

spread_tyrrell = RuleSpreader(TYRRELL_RULE)
