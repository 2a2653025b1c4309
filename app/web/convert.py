"""Conversion between the agent's views, the store's records and the API's payloads.

Plain functions with no state: `jsonable` turns dataclasses, pydantic models, enums and
tuples into JSON data; ``*_records`` build the store's records from the agent's views;
``*_view`` and `tick_event_data` build what the API and the events show.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import logging
import math
from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import TYPE_CHECKING, Any

import orjson
from pydantic import BaseModel

from app.agent.tags import TagFormatError, load_tag_json
from app.engine.vocabulary import GoalStatus
from app.store import repository
from app.store.models import GoalRow

if TYPE_CHECKING:
    from app.web.runner import AgentLike

logger = logging.getLogger(__name__)


def jsonable(value: Any) -> Any:
    """`value` as plain JSON data: dataclasses, pydantic models, enums, tuples, sets;
    non-finite floats become None.

    The plain types are told by their exact type first (a tick's result is thousands of
    them, every tick); anything else, subclasses included, goes through `_jsonable_other`.
    """
    kind = type(value)
    if kind is str or kind is int or kind is bool or value is None:
        return value
    if kind is float:
        return value if math.isfinite(value) else None
    if kind is dict:
        return {k if type(k) is str else str(k): jsonable(v) for k, v in value.items()}
    if kind is list or kind is tuple:
        return [jsonable(v) for v in value]
    return _jsonable_other(value)


def plain_json(value: Any) -> Any:
    """`jsonable(value)`, by a round trip through orjson where it can (twice as fast on a
    tick's result, converted every tick): orjson writes what `jsonable` makes (tuples as
    lists, dataclasses as their fields, enums as their values, non-finite floats as
    null); what it refuses (sets, pydantic models, keys that are not strings, integers
    beyond 64 bits) goes through `jsonable`."""
    try:
        return orjson.loads(orjson.dumps(value))
    except TypeError:
        return jsonable(value)


def _jsonable_other(value: Any) -> Any:
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable(dataclasses.asdict(value))
    if isinstance(value, enum.Enum):
        return jsonable(value.value)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (set, frozenset)):
        return sorted((jsonable(v) for v in value), key=str)
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, datetime):
        return value.isoformat()
    return value


def _source(view: Mapping[str, Any]) -> str | None:
    """The object whose tag taught a goal or behaviour: the ``source`` of `Agent.goals()`
    and `Agent.behaviours()` views (None for the scenario's own)."""
    source = view.get("source")
    return None if source is None else str(source)


def goal_records(views: Any) -> list[repository.GoalRecord]:
    """The agent's goal views as store records."""
    records = []
    for view in jsonable(views):
        records.append(
            repository.GoalRecord(
                name=str(view["name"]),
                motivation=float(view["motivation"]),
                status=GoalStatus(view["status"]),
                source_tag=_source(view),
                reason=view.get("reason"),
                version=int(view.get("version", 1)),
            )
        )
    return records


def behaviour_records(views: Any) -> list[repository.BehaviourRecord]:
    """The agent's behaviour views as store records."""
    records = []
    for view in jsonable(views):
        records.append(
            repository.BehaviourRecord(
                name=str(view["name"]),
                preconditions=list(view.get("preconditions", [])),
                add=list(view.get("add", [])),
                delete=list(view.get("delete", [])),
                action=view.get("action"),
                source_tag=_source(view),
            )
        )
    return records


def behaviour_view(view: Mapping[str, Any]) -> dict[str, Any]:
    """A behaviour as GET /api/behaviours shows it."""
    return {
        "name": str(view["name"]),
        "preconditions": list(view.get("preconditions", [])),
        "add": list(view.get("add", [])),
        "delete": list(view.get("delete", [])),
        "action": view.get("action"),
        "source": _source(view),
        "in_network": bool(view.get("in_network", False)),
    }


MAX_RAW_TAG_BYTES = 64_000
"""A tag's raw content is stored up to this size; a larger one is stored as a note."""


def raw_tag(agent: AgentLike, object_id: str) -> Any:
    """The raw content of an object's tag as the robot read it, for the store.

    The text of `Agent.tag_raw(object_id)`, stored as the JSON value it holds, or as
    text when it is not JSON (a broken tag); None when the agent knows no tag for the
    object. Content above `MAX_RAW_TAG_BYTES` is replaced by
    ``{"truncated": true, "bytes": n}``.
    """
    try:
        text = agent.tag_raw(object_id)
    except Exception:  # the raw copy is a record only; never fail a tick for it
        logger.exception("cannot read back the tag of %r for the store", object_id)
        return None
    if text is None:
        return None
    try:
        raw = jsonable(load_tag_json(text))
    except TagFormatError:  # not JSON, too deep, ...: kept as the text it is (issue 8)
        raw = text
    size = len(json.dumps(raw, default=str).encode())
    return {"truncated": True, "bytes": size} if size > MAX_RAW_TAG_BYTES else raw


def tag_records(result: Mapping[str, Any], agent: AgentLike) -> list[repository.TagRecord]:
    """Tags read (accepted) and rejected at a tick, as store records.

    `result` is `Agent.tick().as_dict()`: ``tags_read`` lists object ids, ``tags_rejected``
    ``{object, reason}`` entries.
    """
    records = [
        repository.TagRecord(name, raw_tag(agent, name), accepted=True)
        for name in result["tags_read"]
    ]
    for rejected in result["tags_rejected"]:
        name = rejected["object"]
        records.append(
            repository.TagRecord(
                name, raw_tag(agent, name), accepted=False, reason=rejected["reason"]
            )
        )
    return records


def goal_view(row: GoalRow) -> dict[str, Any]:
    """A goal as the API and the `goal` event show it."""
    return goal_record_view(row.id, row)


def goal_record_view(goal_id: int, goal: GoalRow | repository.GoalRecord) -> dict[str, Any]:
    """The same view from a store row or from the agent's record (a command's answer)."""
    return {
        "id": goal_id,
        "name": goal.name,
        "motivation": goal.motivation,
        "status": goal.status.value,
        "source": goal.source_tag,
        "reason": goal.reason,
        "version": goal.version,
    }


def tick_event_data(result: Mapping[str, Any]) -> dict[str, Any]:
    """The payload of a `tick` event."""
    return {
        "tick": result.get("tick"),
        "selected": result.get("selected"),
        "energies": result.get("energies", {}),
        "position": result.get("position"),
        "path": result.get("path", []),
        "state": result.get("state", []),
        "learned": result.get("learned", {"goals": [], "behaviours": []}),
        "contributions": result.get("contributions", []),
        "faults": result.get("faults", []),
        "avoided": result.get("avoided", []),
        **select_keys(result, ("subnetworks", "executed", "succeeded")),
    }


def select_keys(data: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """The entries of `data` whose key is in `keys`."""
    return {k: data[k] for k in keys if k in data}
