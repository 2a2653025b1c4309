"""Activation-spreading strategies, one module each, registered by name.

Every strategy has the `Spreader` signature of `app.engine.view`: one iteration of
spreading on a `NetworkView`, returning a `SpreadStep`. Only `app.engine.network`
imports this package; the strategies import their data types from `app.engine.view`.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from app.engine.view import Spreader
from app.engine.vocabulary import Strategy

_ENTRY_POINTS = {
    Strategy.MAES: "app.engine.spreading.maes:spread_maes",
    Strategy.TYRRELL: "app.engine.spreading.tyrrell:spread_tyrrell",
    Strategy.GOAL_DIVISION: "app.engine.spreading.goal_division:spread_goal_division",
    Strategy.SEQUENTIAL: "app.engine.spreading.sequential:spread_sequential",
    Strategy.PACKETS: "app.engine.spreading.packets:spread_packets",
}
"""strategy → "module:attribute" of its spreading function (imported on first use)."""

MAES_FAMILY = frozenset((Strategy.MAES, Strategy.TYRRELL, Strategy.GOAL_DIVISION))
"""The strategies that are Maes' algorithm under a division rule (`maes.RuleSpreader`)."""


def get_spreader(strategy: Strategy) -> Spreader:
    """The spreading function of a strategy (its module imported lazily)."""
    module, _, attribute = _ENTRY_POINTS[strategy].partition(":")
    spreader: Spreader = getattr(importlib.import_module(module), attribute)
    return spreader


def strategy_options(strategy: Strategy, options: Mapping[str, Any]) -> Any:
    """What the strategy's spreader takes as options: a Maes-family strategy's
    `MaesOptions` (read and validated once), the mapping itself for the others."""
    spreader = get_spreader(strategy)
    parse = getattr(spreader, "options", None)
    return parse(options) if parse is not None else options
