"""Injected faults of table 3-1: failed actions, missed detections, corrupt tag reads.

`FaultRates` are the scenario's probabilities (key `faults`); a `FaultInjector` draws
them from a random stream of its own, seeded from the run seed (``"dbn-faults-<seed>"``),
so the world's placement stream and the engine's stream are untouched: a run whose rates
are all 0 draws nothing and is tick for tick the run without faults. Each fault injected
is counted by kind and kept in `events` until the agent collects the tick's list.

- **action failure**: the selected behaviour's action is not carried out this tick
  (nothing but time changes, as for any failed action); the probability is
  `action_failure`, or the behaviour's own entry of `action_failure_by_behaviour`;
- **detection failure**: an object in sensing range is not seen this tick (neither it
  nor its cell is recorded on the memory map);
- **tag failure**: a tag read returns corrupt bytes (the content cut short and ended with
  a byte that is not UTF-8), which the wireless tag manager rejects with its reason; the
  next read returns the tag as it is.
"""

from __future__ import annotations

import json
import random
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class FaultKind(StrEnum):
    """The kinds of injected fault (table 3-1)."""

    ACTION = "action_failure"
    """The selected behaviour's action was not carried out."""
    DETECTION = "detection_failure"
    """An object in sensing range was not seen."""
    TAG = "tag_failure"
    """A tag read returned corrupt bytes."""


def _key(name: str) -> str:
    return " ".join(name.split()).casefold()


@dataclass(frozen=True)
class FaultRates:
    """Probabilities of each fault, each in [0, 1]."""

    action_failure: float = 0.0
    detection_failure: float = 0.0
    tag_failure: float = 0.0
    action_failure_by_behaviour: Mapping[str, float] = field(default_factory=dict)
    """Behaviour name → its own action failure probability (instead of `action_failure`)."""

    def for_behaviour(self, name: str) -> float:
        by_key = {_key(k): v for k, v in self.action_failure_by_behaviour.items()}
        return by_key.get(_key(name), self.action_failure)

    @property
    def none(self) -> bool:
        """No fault can ever be injected."""
        return (
            self.action_failure == 0
            and self.detection_failure == 0
            and self.tag_failure == 0
            and not any(self.action_failure_by_behaviour.values())
        )


class FaultInjector:
    """Draws the faults of one run from its own seeded stream and counts them."""

    def __init__(self, rates: FaultRates | None = None, seed: int = 0) -> None:
        self.rates = rates or FaultRates()
        self.rng = random.Random(f"dbn-faults-{seed}")
        self.counts: dict[str, int] = {kind.value: 0 for kind in FaultKind}
        self.events: list[dict[str, Any]] = []
        """Faults injected since the last `collect`."""

    def _draw(self, p: float) -> bool:
        """True with probability p; draws nothing when p is 0 (or 1)."""
        if p <= 0:
            return False
        return p >= 1 or self.rng.random() < p

    def _inject(self, kind: FaultKind, **detail: str) -> None:
        self.counts[kind.value] += 1
        self.events.append({"type": kind.value, **detail})

    def action_fails(self, behaviour: str) -> bool:
        """Whether the action of `behaviour` fails this tick (counted when it does)."""
        if not self._draw(self.rates.for_behaviour(behaviour)):
            return False
        self._inject(FaultKind.ACTION, behaviour=behaviour)
        return True

    def detection_fails(self, obj: str) -> bool:
        """Whether object `obj`, in sensing range, goes unseen this tick."""
        if not self._draw(self.rates.detection_failure):
            return False
        self._inject(FaultKind.DETECTION, object=obj)
        return True

    def read_tag(self, obj: str, raw: Any) -> Any:
        """The content a tag read returns: `raw`, or corrupt bytes of it with probability
        `tag_failure` (cut at a random point and ended with 0xFF, never valid JSON)."""
        if raw is None or not self._draw(self.rates.tag_failure):
            return raw
        if isinstance(raw, bytes):
            data = raw
        elif isinstance(raw, str):
            data = raw.encode()
        else:
            data = json.dumps(raw, separators=(",", ":"), ensure_ascii=False, default=str).encode()
        cut = self.rng.randrange(len(data)) if data else 0
        self._inject(FaultKind.TAG, object=obj)
        return data[:cut] + b"\xff"

    def collect(self) -> list[dict[str, Any]]:
        """The faults injected since the last call, oldest first."""
        events, self.events = self.events, []
        return events

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        version, internal, gauss = self.rng.getstate()
        return {
            "counts": dict(self.counts),
            "events": [dict(e) for e in self.events],
            "rng": [version, list(internal), gauss],
        }

    def load_data(self, data: Mapping[str, Any]) -> None:
        self.counts = {kind.value: int(data["counts"].get(kind.value, 0)) for kind in FaultKind}
        self.events = [dict(e) for e in data["events"]]
        version, internal, gauss = data["rng"]
        self.rng.setstate((int(version), tuple(int(v) for v in internal), gauss))
