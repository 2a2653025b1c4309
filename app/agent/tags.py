"""The wireless tag manager (§3.2, figure 3-3): reads, validates and remembers tags.

A tag is a small JSON document on an object:

```json
{"id": "kitchen", "kind": "oven", "name": "Kitchen",
 "goals": [{"name": "Bake Cake", "condition": "Bake Cake", "motivation": 1.0}],
 "behaviours": [{"name": "Heat Oven", "preconditions": ["Oven Off", "Near Kitchen"],
                 "add": ["Oven On"], "delete": ["Oven Off"], "action": null}],
 "propositions": ["Oven Off", "Tin Empty", "Need Sugar"]}
```

`propositions` are the object's internal propositions that start true (restarting a goal
restores them, §5.1.3). Actions are data the simulator understands; no code travels on a tag.

Tags have little storage (§1.3.2): a tag larger than `max_bytes` is rejected, and so is
one that is not JSON, not an object, or does not fit the schema; the reason is recorded
in plain words and the robot goes on, treating the object as tag-less (table 3-1,
"broken wireless tags"). Reading is idempotent: a tag read before (same object, same
content) gives nothing new, and a rejected tag is reported once.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from app.engine.model import Behaviour
from app.sim.world import Action

DEFAULT_MAX_BYTES = 4096
_TEXT = Field(min_length=1, max_length=100)
_LIST: Any = Field(default_factory=list, max_length=32)


class _TagModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, str_strip_whitespace=True)


class TagGoal(_TagModel):
    name: str = _TEXT
    condition: str | None = Field(None, min_length=1, max_length=100)
    motivation: float = Field(1.0, ge=0, le=1, allow_inf_nan=False)


class TagAction(_TagModel):
    type: str = Field(min_length=1, max_length=20)
    target: str | None = Field(None, min_length=1, max_length=100)

    @model_validator(mode="after")
    def _understood(self) -> TagAction:
        Action.from_data({"type": self.type, "target": self.target})
        return self

    def to_action(self) -> dict[str, str | None]:
        return {"type": self.type, "target": self.target}


class TagBehaviour(_TagModel):
    name: str = _TEXT
    preconditions: list[str] = _LIST
    add: list[str] = _LIST
    delete: list[str] = _LIST
    action: TagAction | None = None

    @field_validator("preconditions", "add", "delete")
    @classmethod
    def _short_props(cls, value: list[str]) -> list[str]:
        for p in value:
            if not 1 <= len(p.strip()) <= 100:
                raise ValueError("each proposition must have 1 to 100 characters")
        return value

    def to_behaviour(self) -> Behaviour:
        """The engine's behaviour taught by this tag entry."""
        return Behaviour(
            self.name,
            tuple(self.preconditions),
            tuple(self.add),
            tuple(self.delete),
            self.action.to_action() if self.action is not None else None,
        )


class WirelessTag(_TagModel):
    """The validated content of a wireless tag (figure 3-3)."""

    id: str = Field(min_length=1, max_length=64)
    kind: str = Field("object", min_length=1, max_length=64)
    name: str | None = Field(None, min_length=1, max_length=100)
    goals: list[TagGoal] = Field(default_factory=list, max_length=8)
    behaviours: list[TagBehaviour] = Field(default_factory=list, max_length=32)
    propositions: list[str] = _LIST

    @field_validator("propositions")
    @classmethod
    def _short(cls, value: list[str]) -> list[str]:
        return TagBehaviour._short_props(value)


@dataclass(frozen=True)
class TagRejection:
    """A tag that could not be used, and why (in words a person can act on)."""

    object: str
    reason: str

    def as_dict(self) -> dict[str, str]:
        return {"object": self.object, "reason": self.reason}


@dataclass(frozen=True)
class TagReading:
    """The outcome of reading one tag that was not read before."""

    object: str
    tag: WirelessTag | None
    rejection: TagRejection | None = None


def _digest(raw: Any) -> str:
    if isinstance(raw, str | bytes):
        data = raw.encode() if isinstance(raw, str) else raw
    else:
        data = json.dumps(raw, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(data).hexdigest()[:16]


def _size(raw: Any) -> int:
    if isinstance(raw, bytes):
        return len(raw)
    if isinstance(raw, str):
        return len(raw.encode())
    return len(json.dumps(raw, separators=(",", ":"), ensure_ascii=False, default=str).encode())


def describe_errors(error: ValidationError, limit: int = 3) -> str:
    """A pydantic error in plain words: 'behaviours.0.add: Input should be a valid list'."""
    parts = []
    for item in error.errors()[:limit]:
        where = ".".join(str(p) for p in item["loc"]) or "tag"
        parts.append(f"{where}: {item['msg']}")
    more = len(error.errors()) - limit
    if more > 0:
        parts.append(f"and {more} more")
    return "; ".join(parts)


class WirelessTagManager:
    """Reads tags within range, validates them, and remembers what it has read."""

    def __init__(self, max_bytes: int = DEFAULT_MAX_BYTES) -> None:
        self.max_bytes = max_bytes
        self.tags: dict[str, WirelessTag] = {}
        """Object id → its accepted tag."""
        self._seen: dict[str, str] = {}
        """Object id → digest of the content last read (accepted or rejected)."""
        self.rejections: dict[str, TagRejection] = {}
        self._accepted: dict[str, str] = {}
        """Object id → digest of its accepted content (a corrupt read in between teaches
        nothing twice when the good content comes back)."""

    def is_new(self, object_id: str, raw: Any) -> bool:
        """Whether reading this content would be a new reading (the content differs from
        what was last read from the object)."""
        return raw is not None and self._seen.get(object_id) != _digest(raw)

    def read(self, object_id: str, raw: Any) -> TagReading | None:
        """Read an object's tag; None when this content was read before (or there is none)."""
        if raw is None:
            return None
        digest = _digest(raw)
        if self._seen.get(object_id) == digest:
            return None
        self._seen[object_id] = digest
        if self._accepted.get(object_id) == digest:
            self.rejections.pop(object_id, None)
            return None
        tag, reason = self.parse(object_id, raw)
        if tag is None:
            rejection = TagRejection(object_id, reason)
            self.rejections[object_id] = rejection
            return TagReading(object_id, None, rejection)
        self.rejections.pop(object_id, None)
        self.tags[object_id] = tag
        self._accepted[object_id] = digest
        return TagReading(object_id, tag)

    def parse(self, object_id: str, raw: Any) -> tuple[WirelessTag | None, str]:
        """Validate raw tag content; (tag, "") or (None, the reason it was rejected)."""
        size = _size(raw)
        if size > self.max_bytes:
            return None, (
                f"tag is {size} bytes, more than the {self.max_bytes} bytes a tag may hold"
            )
        data = raw
        if isinstance(raw, str | bytes):
            try:
                data = json.loads(raw)
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                return None, f"tag is not valid JSON: {exc}"
        if not isinstance(data, dict):
            return None, f"a tag must be a JSON object, not {type(data).__name__}"
        try:
            tag = WirelessTag.model_validate(data)
        except ValidationError as exc:
            return None, f"tag does not fit the tag format: {describe_errors(exc)}"
        if tag.id != object_id:
            return None, f"tag says it belongs to {tag.id!r}, but it is on {object_id!r}"
        names = [b.name for b in tag.behaviours]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            return None, f"tag names behaviours twice: {', '.join(duplicates)}"
        return tag, ""

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        return {
            "seen": dict(self._seen),
            "tags": {k: v.model_dump(mode="json") for k, v in self.tags.items()},
            "rejections": {k: v.reason for k, v in self.rejections.items()},
            "accepted": dict(self._accepted),
        }

    def load_data(self, data: dict[str, Any]) -> None:
        self._seen = dict(data["seen"])
        self.tags = {k: WirelessTag.model_validate(v) for k, v in dict(data["tags"]).items()}
        self.rejections = {k: TagRejection(k, v) for k, v in dict(data["rejections"]).items()}
        self._accepted = dict(data.get("accepted", {}))
