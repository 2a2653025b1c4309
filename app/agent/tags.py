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

Tags are hostile until proven otherwise (issue 8):

- **Parsing.** Bytes must be UTF-8 and text must be JSON (no ``NaN``, no key twice in
  one object); nesting deeper than `MAX_DEPTH` is measured *before* anything parses or
  serialises the tag (a linear scan of the text, an iterative walk of data), so a 4 KB
  tag nested 2 000 arrays deep is a recorded rejection, never a RecursionError. Every
  parser of tag content goes through `WirelessTagManager.parse` (the omniscient planner
  of `app.experiments.grid_run` too) or `load_tag_json`.
- **Text.** Every string from a tag is NFKC-normalised with its white space collapsed;
  one holding a control character (NUL, the ESC of ANSI sequences, line breaks), a bidi
  control or another invisible format character is rejected, naming the code point.
- **Look-alikes.** `name_warnings` flags a name that mixes scripts (a Cyrillic 'а' in
  "Bаke Cake") or whose `skeleton` (NFKC, case folded, `CONFUSABLES` mapped) equals
  that of another known name; ``GET /api/tags`` shows them per tag as ``warnings``.
  Who may define a name is the agent's rule (`app.agent.agent`): a tag never redefines
  a goal or behaviour that another source defined.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from functools import partial
from typing import Annotated, Any, Final

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StrictInt,
    StrictStr,
    ValidationError,
    model_validator,
)

from app.agent.ontology import OntologySpec
from app.engine.model import MAX_ALTERNATIVES, AnyOf, Behaviour, Precondition
from app.scenarios.subnetworks import duplicate_names, network_problem
from app.sim.world import Action

DEFAULT_MAX_BYTES = 4096
MAX_DEPTH: Final = 16
"""Deepest JSON nesting a tag may have (a real tag needs 4: tag, list, entry, action)."""
_REFUSED_CATEGORIES: Final = frozenset({"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"})
"""Unicode categories refused in tag text: controls, format characters (bidi controls,
zero-width characters), surrogates, private use, unassigned, line/paragraph separators."""


class TagFormatError(ValueError):
    """Tag content that cannot be read as a tag; the message is the recorded reason."""


def clean_text(value: str, max_length: int = 100) -> str:
    """`value` NFKC-normalised with white space collapsed; ValueError if it holds a control
    or invisible format character, or grows past `max_length` characters."""
    text = " ".join(unicodedata.normalize("NFKC", value).split())
    for char in text:
        if unicodedata.category(char) in _REFUSED_CATEGORIES:
            name = unicodedata.name(char, "unnamed")
            raise ValueError(
                f"contains the control or invisible character U+{ord(char):04X} ({name})"
            )
    if not text:
        raise ValueError("is empty")
    if len(text) > max_length:
        raise ValueError(f"has more than {max_length} characters")
    return text


Text = Annotated[
    str, Field(min_length=1, max_length=100), AfterValidator(partial(clean_text, max_length=100))
]
"""Tag text (a name, condition, proposition or target): 1 to 100 clean characters."""
ShortText = Annotated[
    str, Field(min_length=1, max_length=64), AfterValidator(partial(clean_text, max_length=64))
]
"""An object id or kind: 1 to 64 clean characters."""
ActionName = Annotated[
    str, Field(min_length=1, max_length=20), AfterValidator(partial(clean_text, max_length=20))
]
_LIST: Any = Field(default_factory=list, max_length=32)


class _TagModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, str_strip_whitespace=True)


class TagGoal(_TagModel):
    name: Text
    condition: Text | None = None
    motivation: float = Field(1.0, ge=0, le=1, allow_inf_nan=False, strict=True)


class TagAction(_TagModel):
    type: ActionName
    target: Text | None = None

    @model_validator(mode="after")
    def _understood(self) -> TagAction:
        Action.from_data({"type": self.type, "target": self.target})
        return self

    def to_action(self) -> dict[str, str | None]:
        return {"type": self.type, "target": self.target}


class TagAnyOf(_TagModel):
    """An OR precondition entry, ``{"any": [...]}``: one alternative suffices (§7.3.3).
    At most 8 alternatives (`MAX_ALTERNATIVES`), so a tag cannot make a behaviour's links
    multiply."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, str_strip_whitespace=True, serialize_by_alias=True
    )
    alternatives: list[Text] = Field(alias="any", min_length=1, max_length=MAX_ALTERNATIVES)


class TagBehaviour(_TagModel):
    name: Text
    preconditions: list[Text | TagAnyOf] = _LIST
    add: list[Text] = _LIST
    delete: list[Text] = _LIST
    action: TagAction | None = None
    network: TagNetwork | None = None
    """A high-level behaviour's own sub-network (`app.agent.hierarchy`); bounded by
    `app.scenarios.subnetworks` when the tag is read."""

    @model_validator(mode="after")
    def _acts_through_network(self) -> TagBehaviour:
        if self.network is not None and self.action is not None:
            raise ValueError("a behaviour with a network acts through it and has no action")
        return self

    @model_validator(mode="after")
    def _entries(self) -> TagBehaviour:
        """Each proposition in one precondition entry only (`model.Behaviour`)."""
        self.to_behaviour()
        return self

    def entries(self) -> tuple[Precondition, ...]:
        """The engine's precondition entries."""
        return tuple(
            p if isinstance(p, str) else AnyOf(tuple(p.alternatives)) for p in self.preconditions
        )

    def to_behaviour(self) -> Behaviour:
        """The engine's behaviour taught by this tag entry (a high-level one with an empty
        add list adds its sub-goals' conditions)."""
        add = tuple(self.add)
        if not add and self.network is not None:
            add = tuple(g.condition or g.name for g in self.network.goals)
        return Behaviour(
            self.name,
            self.entries(),
            add,
            tuple(self.delete),
            self.action.to_action() if self.action is not None else None,
        )


MAX_FREE_KEYS: Final = 8
_VERSION = re.compile(r"^\d{1,9}(\.\d{1,9}){0,2}$")


def version_key(version: int | str) -> tuple[int, int, int]:
    """A tag version as (major, minor, patch): an integer n is n.0.0, "1.2" is 1.2.0.
    Versions compare as these tuples (no pre-release labels)."""
    if isinstance(version, int):
        return (version, 0, 0)
    parts = [int(p) for p in version.split(".")]
    return (parts + [0, 0])[0], (parts + [0, 0])[1], (parts + [0, 0])[2]


def _version(value: int | str) -> int | str:
    if isinstance(value, bool):
        raise ValueError("a version is an integer or text like '1.2.3', not a flag")
    if isinstance(value, int):
        if not 0 <= value < 10**9:
            raise ValueError("an integer version must be from 0 to 999999999")
        return value
    if not _VERSION.match(value):
        raise ValueError(f"version {value[:20]!r} is not an integer or 'MAJOR[.MINOR[.PATCH]]'")
    return value


def _expiry(value: int | str) -> int | str:
    if isinstance(value, bool):
        raise ValueError("expires is a tick number or an ISO-8601 time, not a flag")
    if isinstance(value, int):
        if value < 0:
            raise ValueError("an expiry tick must be 0 or more")
        return value
    parse_time(value)
    return value


def parse_time(value: str) -> datetime:
    """An ISO-8601 time with its offset ('2019-01-01T00:10:00Z'); ValueError otherwise."""
    try:
        moment = datetime.fromisoformat(value)
    except ValueError:
        raise ValueError(f"{value[:40]!r} is not an ISO-8601 time") from None
    if moment.tzinfo is None:
        raise ValueError(f"{value[:40]!r} has no time zone (add Z or +00:00)")
    return moment


class TagMetadata(BaseModel):
    """`metadata` of a tag (§6.5.4, §7.3 item 6): who made it, its version, when it
    expires, and up to `MAX_FREE_KEYS` free keys with short scalar values (weight, colour,
    grip, ...), kept and shown but not interpreted."""

    model_config = ConfigDict(extra="allow", frozen=True, str_strip_whitespace=True)

    maker: ShortText | None = None
    version: Annotated[StrictInt | StrictStr, AfterValidator(_version)] | None = Field(
        None, description="an integer or 'MAJOR[.MINOR[.PATCH]]'; compared as (major, minor, patch)"
    )
    expires: Annotated[StrictInt | StrictStr, AfterValidator(_expiry)] | None = Field(
        None,
        description="a tick (the tag is ignored when read after it) or an ISO-8601 time on "
        "the run's simulated clock (options start_time, seconds_per_tick)",
    )

    @model_validator(mode="after")
    def _free_keys(self) -> TagMetadata:
        extra = self.model_extra or {}
        if len(extra) > MAX_FREE_KEYS:
            raise ValueError(f"metadata holds more than {MAX_FREE_KEYS} free keys")
        for key, value in extra.items():
            clean_text(key, max_length=32)
            if isinstance(value, str):
                if len(value) > 100:
                    raise ValueError(f"metadata {key!r} has more than 100 characters")
                clean_text(value)
            elif isinstance(value, float):
                if not math.isfinite(value):
                    raise ValueError(f"metadata {key!r} is not a finite number")
            elif not isinstance(value, int | bool):
                raise ValueError(f"metadata {key!r} must be text, a number or a flag")
        return self

    def free(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class TagNetwork(_TagModel):
    """A sub-network on a tag: goals and behaviours, as a tag's own."""

    goals: list[TagGoal] = Field(min_length=1, max_length=8)
    behaviours: list[TagBehaviour] = Field(min_length=1, max_length=32)

    @model_validator(mode="after")
    def _unique_names(self) -> TagNetwork:
        for kind, names in (
            ("goals", [g.name for g in self.goals]),
            ("behaviours", [b.name for b in self.behaviours]),
        ):
            twice = duplicate_names(names)
            if twice:
                raise ValueError(f"the network names {kind} twice: {', '.join(twice)}")
        return self


TagBehaviour.model_rebuild()


class WirelessTag(_TagModel):
    """The validated content of a wireless tag (figure 3-3)."""

    id: ShortText
    kind: ShortText = "object"
    name: Text | None = None
    goals: list[TagGoal] = Field(default_factory=list, max_length=8)
    behaviours: list[TagBehaviour] = Field(default_factory=list, max_length=32)
    propositions: list[Text] = _LIST
    ontology: OntologySpec | None = Field(
        None, description="synonyms and is_a of the tag's terms (app.agent.ontology)"
    )
    metadata: TagMetadata | None = None


@dataclass(frozen=True)
class Clock:
    """The run's simulated clock: tick t is `start` + t · `seconds_per_tick` (never the
    wall clock, so a run stays reproducible)."""

    start: datetime = datetime(2019, 1, 1, tzinfo=UTC)
    seconds_per_tick: float = 1.0

    def at(self, tick: int) -> datetime:
        return self.start + timedelta(seconds=tick * self.seconds_per_tick)


def expiry_reason(tag: WirelessTag, tick: int, clock: Clock) -> str | None:
    """Why a tag read at `tick` is expired, or None. An integer expiry is a tick: the tag
    is ignored when read after it; a time is compared to the simulated clock."""
    meta = tag.metadata
    if meta is None or meta.expires is None:
        return None
    if isinstance(meta.expires, int):
        if tick > meta.expires:
            return f"tag expired at tick {meta.expires} (read at tick {tick}); ignored"
        return None
    now = clock.at(tick)
    if now > parse_time(meta.expires):
        return (
            f"tag expired at {meta.expires} (read at tick {tick}, simulated time "
            f"{now.isoformat()}); ignored"
        )
    return None


def version_reason(tag: WirelessTag, previous: WirelessTag | None) -> tuple[bool, str | None]:
    """(whether `tag` replaces `previous`, why it is ignored or None).

    A tag replaces the one accepted before on the same object when both carry metadata
    with the same maker and a version, and its version is newer; an older or equal one is
    ignored with the reason. Without maker or version on either, a changed tag is read as
    before (what it adds is learned, nothing is replaced)."""
    old = previous.metadata if previous is not None else None
    new = tag.metadata
    if old is None or new is None or old.maker is None or old.maker != new.maker:
        return False, None
    if old.version is None or new.version is None:
        return False, None
    if version_key(new.version) <= version_key(old.version):
        return False, (
            f"version {new.version} of {new.maker}'s tag is not newer than version "
            f"{old.version} already read; ignored"
        )
    return True, None


def metadata_view(raw: Any) -> dict[str, Any] | None:
    """A tag's metadata from its raw stored data, validated (None when it has none or it
    does not validate), for the GUI's tag panel."""
    if not isinstance(raw, dict) or data_depth(raw) > MAX_DEPTH:
        return None
    meta = raw.get("metadata")
    if not isinstance(meta, dict):
        return None
    try:
        return TagMetadata.model_validate(meta).model_dump(mode="json", exclude_none=True)
    except ValidationError:
        return None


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
    replaces: WirelessTag | None = None
    """The older version of the same maker's tag this one replaces (`version_reason`)."""
    unreadable: bool = False
    """The content could not be parsed as a tag (corrupt, or not a tag at all): reading
    it again may give another result, unlike an expired or older tag."""


def text_depth(text: str, limit: int = MAX_DEPTH) -> int:
    """The deepest ``[``/``{`` nesting of JSON text, strings skipped; a linear scan that
    stops as soon as the depth passes `limit` (returning limit + 1)."""
    depth = deepest = 0
    in_string = escaped = False
    for char in text:
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > limit:
                    return deepest
        elif char in "]}":
            depth -= 1
    return deepest


def data_depth(value: Any, limit: int = MAX_DEPTH) -> int:
    """The deepest list/dict nesting of Python data, walked without recursion; stops as
    soon as the depth passes `limit` (returning limit + 1)."""
    deepest = 0
    stack: list[tuple[Any, int]] = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list | tuple):
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > limit:
                    return deepest
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth) for child in children)
    return deepest


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [k for k, _ in pairs]
    if len(set(keys)) != len(keys):
        twice = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"an object names {', '.join(repr(k) for k in twice[:3])} twice")
    return dict(pairs)


def load_tag_json(raw: str | bytes, max_depth: int = MAX_DEPTH) -> Any:
    """Tag text (or UTF-8 bytes) as JSON data; `TagFormatError` with the reason otherwise.

    Depth is measured before parsing, so no input can make the parser recurse deeply;
    RecursionError and every decoding error still end as a `TagFormatError`.
    """
    if isinstance(raw, bytes):
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise TagFormatError(
                f"tag is not UTF-8 text: {exc.reason} at byte {exc.start}"
            ) from None
    depth = text_depth(raw, max_depth)
    if depth > max_depth:
        raise TagFormatError(f"tag nests more than {max_depth} levels deep")
    try:
        return json.loads(raw, parse_constant=_no_constant, object_pairs_hook=_unique_keys)
    except (ValueError, RecursionError) as exc:
        raise TagFormatError(f"tag is not valid JSON: {str(exc)[:200]}") from None


def _digest(raw: Any) -> str:
    if isinstance(raw, str | bytes):
        data = raw.encode("utf-8", errors="surrogatepass") if isinstance(raw, str) else raw
    elif data_depth(raw) > MAX_DEPTH:
        data = b"too deep"
    else:
        data = json.dumps(raw, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(data).hexdigest()[:16]


def _size(raw: Any) -> int:
    if isinstance(raw, bytes):
        return len(raw)
    if isinstance(raw, str):
        return len(raw.encode("utf-8", errors="surrogatepass"))
    return len(json.dumps(raw, separators=(",", ":"), ensure_ascii=False, default=str).encode())


CONFUSABLES: Final = {
    # Cyrillic letters that look like Latin ones (after case folding)
    "а": "a", "в": "b", "е": "e", "ё": "e", "к": "k", "м": "m", "н": "h", "о": "o",
    "р": "p", "с": "c", "т": "t", "у": "y", "х": "x", "ѕ": "s", "і": "i", "ї": "i",
    "ј": "j", "һ": "h", "ԁ": "d", "ԛ": "q", "ԝ": "w", "ӏ": "l", "ү": "y", "ɡ": "g",
    # Greek
    "α": "a", "β": "b", "ε": "e", "ζ": "z", "η": "h", "ι": "i", "κ": "k", "μ": "m",
    "ν": "v", "ο": "o", "ρ": "p", "τ": "t", "υ": "u", "χ": "x", "γ": "y", "ϲ": "c",
    # Latin and digits that pass for one another
    "0": "o", "1": "l", "|": "l", "ı": "i", "ſ": "s",
}  # fmt: skip
"""Letters mapped to the Latin letter they pass for, for `skeleton` (our own short list
of the common Latin/Cyrillic/Greek look-alikes, not Unicode's full confusables table)."""


def skeleton(name: str) -> str:
    """What a name looks like: NFKC, case folded, white space collapsed, `CONFUSABLES`
    mapped, combining marks dropped, ``rn`` read as ``m``. Equal skeletons, different
    names: a look-alike."""
    text = " ".join(unicodedata.normalize("NFKC", name).casefold().split())
    text = "".join(CONFUSABLES.get(c, c) for c in unicodedata.normalize("NFD", text))
    text = "".join(c for c in text if not unicodedata.combining(c))
    return text.replace("rn", "m")


def scripts(name: str) -> list[str]:
    """The scripts of the letters in `name` after NFKC (the first word of each letter's
    Unicode name: LATIN, CYRILLIC, GREEK, ...), in order of first use."""
    found: list[str] = []
    for char in unicodedata.normalize("NFKC", name):
        if unicodedata.category(char).startswith("L"):
            script = unicodedata.name(char, "UNKNOWN").split(" ")[0]
            if script not in found:
                found.append(script)
    return found


@dataclass(frozen=True)
class KnownName:
    """A goal or behaviour name known to the robot and who defined it (None: the robot's
    own scenario)."""

    name: str
    kind: str
    source: str | None


def source_words(source: str | None) -> str:
    """Who defined a name, in words: 'tag kitchen' or 'the robot's own scenario'."""
    return "the robot's own scenario" if source is None else f"tag {source}"


def name_warnings(names: Iterable[str], known: Iterable[KnownName]) -> list[str]:
    """Warnings about look-alike names: a name mixing scripts, or a name whose `skeleton`
    equals that of a different known name."""
    by_skeleton: dict[str, list[KnownName]] = {}
    for entry in known:
        by_skeleton.setdefault(skeleton(entry.name), []).append(entry)
    warnings: list[str] = []
    for name in dict.fromkeys(names):
        mixed = scripts(name)
        if len(mixed) > 1:
            listed = " and ".join(s.title() for s in mixed)
            warnings.append(f"{name!r} mixes {listed} letters")
        for other in by_skeleton.get(skeleton(name), []):
            if other.name != name:
                warnings.append(
                    f"{name!r} looks like the {other.kind} {other.name!r} "
                    f"(defined by {source_words(other.source)})"
                )
    return warnings


def tag_names(raw: Any) -> list[str]:
    """The goal and behaviour names a tag's raw JSON data declares (strings only; [] for
    anything that is not a tag object)."""
    if not isinstance(raw, dict) or data_depth(raw) > MAX_DEPTH:
        return []
    names: list[str] = []
    for key in ("goals", "behaviours"):
        entries = raw.get(key)
        if isinstance(entries, list):
            for entry in entries[:64]:
                if isinstance(entry, dict) and isinstance(entry.get("name"), str):
                    names.append(entry["name"][:200])
    return names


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
        self.failed_reads: dict[str, int] = {}
        """Object id → unreadable contents read from it since its last accepted one."""

    def is_new(self, object_id: str, raw: Any) -> bool:
        """Whether reading this content would be a new reading (the content differs from
        what was last read from the object)."""
        return raw is not None and self._seen.get(object_id) != _digest(raw)

    def read(
        self, object_id: str, raw: Any, *, tick: int = 0, clock: Clock | None = None
    ) -> TagReading | None:
        """Read an object's tag at `tick`; None when this content was read before (or there
        is none). An expired tag, or an older or equal version of the tag read before, is
        a rejection with its reason (`expiry_reason`, `version_reason`)."""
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
        unreadable = tag is None
        if unreadable:
            self.failed_reads[object_id] = self.failed_reads.get(object_id, 0) + 1
        replaces = False
        if tag is not None:
            previous = self.tags.get(object_id)
            replaces, old = version_reason(tag, previous)
            why = expiry_reason(tag, tick, clock or Clock()) or old
            if why is not None:
                tag, reason = None, why
        if tag is None:
            rejection = TagRejection(object_id, reason)
            self.rejections[object_id] = rejection
            return TagReading(object_id, None, rejection, unreadable=unreadable)
        self.rejections.pop(object_id, None)
        self.failed_reads.pop(object_id, None)
        replaced = self.tags.get(object_id) if replaces else None
        self.tags[object_id] = tag
        self._accepted[object_id] = digest
        return TagReading(object_id, tag, replaces=replaced)

    def parse(self, object_id: str, raw: Any) -> tuple[WirelessTag | None, str]:
        """Validate raw tag content; (tag, "") or (None, the reason it was rejected).

        Never raises for any content: depth is checked before the size is measured or
        anything is parsed, and decoding, JSON and schema errors become reasons.
        """
        try:
            return self._parse(object_id, raw)
        except TagFormatError as exc:
            return None, str(exc)
        except (RecursionError, ValueError, TypeError) as exc:
            return None, f"tag could not be read: {type(exc).__name__}"

    def _parse(self, object_id: str, raw: Any) -> tuple[WirelessTag | None, str]:
        if not isinstance(raw, str | bytes) and data_depth(raw) > MAX_DEPTH:
            return None, f"tag nests more than {MAX_DEPTH} levels deep"
        size = _size(raw)
        if size > self.max_bytes:
            return None, (
                f"tag is {size} bytes, more than the {self.max_bytes} bytes a tag may hold"
            )
        data = load_tag_json(raw) if isinstance(raw, str | bytes) else raw
        if not isinstance(data, dict):
            return None, f"a tag must be a JSON object, not {type(data).__name__}"
        try:
            tag = WirelessTag.model_validate(data)
        except ValidationError as exc:
            return None, f"tag does not fit the tag format: {describe_errors(exc)}"
        if tag.id != object_id:
            return None, f"tag says it belongs to {tag.id!r}, but it is on {object_id!r}"
        for kind, entries in (("goals", tag.goals), ("behaviours", tag.behaviours)):
            names = [e.name for e in entries]
            duplicates = sorted({n for n in names if names.count(n) > 1})
            if duplicates:
                return None, f"tag names {kind} twice: {', '.join(duplicates)}"
        problem = network_problem(tag.behaviours)
        if problem is not None:
            return None, f"tag does not fit the tag format: {problem}"
        return tag, ""

    # --- snapshots -----------------------------------------------------------------------

    def to_data(self) -> dict[str, Any]:
        return {
            "seen": dict(self._seen),
            "tags": {k: v.model_dump(mode="json") for k, v in self.tags.items()},
            "rejections": {k: v.reason for k, v in self.rejections.items()},
            "accepted": dict(self._accepted),
            "failed_reads": dict(self.failed_reads),
        }

    def load_data(self, data: dict[str, Any]) -> None:
        self._seen = dict(data["seen"])
        self.tags = {k: WirelessTag.model_validate(v) for k, v in dict(data["tags"]).items()}
        self.rejections = {k: TagRejection(k, v) for k, v in dict(data["rejections"]).items()}
        self._accepted = dict(data.get("accepted", {}))
        self.failed_reads = {k: int(v) for k, v in dict(data.get("failed_reads", {})).items()}
