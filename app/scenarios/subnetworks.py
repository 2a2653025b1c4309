"""Bounds on hierarchical networks (§3.4, §5.1.2): a behaviour's own sub-network.

A behaviour may carry `network` (goals and behaviours, the same schema as a scenario's or
a tag's), and a behaviour of that network may carry one in turn. Tags are untrusted, so
the tree is bounded before anything runs it:

- **depth** ≤ `MAX_NETWORK_DEPTH` (3) levels of sub-network under a behaviour of the
  top-level network: a tag whose third-level leaf carries an action is 13 JSON levels
  deep, inside the tag manager's 16 (`app.agent.tags.MAX_DEPTH`);
- **size** ≤ `MAX_NETWORK_BEHAVIOURS` (64) behaviours in one behaviour's whole tree.

`network_problem` names the first breach by its JSON path
(`behaviours.0.network.behaviours.1.network`), which is how a scenario error and a tag
rejection both report it. The walk is iterative.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Final

MAX_NETWORK_DEPTH: Final = 3
"""Levels of sub-network a top-level behaviour may have (Make Breakfast → Make Tea → …: 2)."""
MAX_NETWORK_BEHAVIOURS: Final = 64
"""Behaviours in one top-level behaviour's whole tree of sub-networks."""


def network_problem(behaviours: Sequence[Any], prefix: str = "behaviours") -> str | None:
    """Why this list of behaviours breaks the bounds (path and reason), or None.

    Each behaviour is read through its `network` attribute (None or an object with
    `behaviours`); depth 1 is a top-level behaviour's own network.
    """
    for index, top in enumerate(behaviours):
        root = f"{prefix}.{index}"
        total = 0
        stack: list[tuple[Any, str, int]] = [(top, root, 0)]
        while stack:
            behaviour, path, depth = stack.pop()
            network = getattr(behaviour, "network", None)
            if network is None:
                continue
            here = f"{path}.network"
            if depth + 1 > MAX_NETWORK_DEPTH:
                return (
                    f"{here}: sub-networks nest more than {MAX_NETWORK_DEPTH} levels deep "
                    f"under {root}"
                )
            children = list(network.behaviours)
            total += len(children)
            if total > MAX_NETWORK_BEHAVIOURS:
                return (
                    f"{root}: its sub-networks hold more than {MAX_NETWORK_BEHAVIOURS} behaviours"
                )
            stack.extend(
                (child, f"{here}.behaviours.{i}", depth + 1) for i, child in enumerate(children)
            )
    return None


def duplicate_names(names: Sequence[str]) -> list[str]:
    """Names given more than once, sorted."""
    return sorted({n for n in names if names.count(n) > 1})
