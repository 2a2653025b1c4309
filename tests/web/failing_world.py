"""A tiny grid world whose one learned goal fails within a few ticks (for service tests).

The charger stands next to the robot's start; its tag teaches Charge Battery, whose only
behaviour walks to a cable that does not exist: its action fails every time, and after
`ACTION_RETRIES` failures in a row the goal is `failed`.
"""

from __future__ import annotations

from typing import Any

FAILING_WORLD: dict[str, Any] = {
    "name": "failing-world",
    "strategy": "maes",
    "goals": [{"name": "Explore", "condition": "Explored", "motivation": 0.3}],
    "behaviours": [
        {
            "name": "Move to Unexplored",
            "preconditions": ["Unexplored"],
            "add": ["Explored"],
            "delete": ["Unexplored"],
            "action": {"type": "explore"},
        }
    ],
    "ticks": 100,
    "world": {
        "map": "2 2 2 2 2\n2 9 8 0 2\n2 2 2 2 2",
        "objects": [
            {
                "id": "charger",
                "name": "Charger",
                "marker": "8",
                "portable": False,
                "tag": {
                    "id": "charger",
                    "name": "Charger",
                    "goals": [
                        {"name": "Charge Battery", "condition": "Battery Charged", "motivation": 1}
                    ],
                    "behaviours": [
                        {
                            "name": "Fetch Cable",
                            "preconditions": ["Near Charger"],
                            "add": ["Battery Charged"],
                            "action": {"type": "go_to", "target": "Cable"},
                        }
                    ],
                },
            }
        ],
    },
}
