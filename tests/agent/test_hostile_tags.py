"""A corpus of hostile wireless tags (issue 8): through the tag manager, and in real runs.

Each entry of `CORPUS` is a tag someone could write on an object: nested 2 000 arrays
deep, huge, holding NUL, ANSI escapes or bidi controls, Cyrillic look-alikes, markup,
wrong types, bytes that are not UTF-8. The tag manager must reject each bad one with a
recorded reason (never raise), accept the harmless ones with their text normalised, and
the robot must run on: in `run_grid` (what `dbn run` does, including the omniscient
planner's second reading of the tags) and in the service, where ``/api/tags`` shows the
rejections and the look-alike warnings.
"""

from __future__ import annotations

import copy
import json
import unicodedata
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.agent.agent import Agent
from app.agent.tags import (
    MAX_DEPTH,
    KnownName,
    WirelessTagManager,
    clean_text,
    data_depth,
    load_tag_json,
    name_warnings,
    skeleton,
    tag_names,
    text_depth,
)
from app.experiments.grid_run import optimal_ticks, run_grid
from app.scenarios.loader import load_document
from app.scenarios.schema import ScenarioSpec


def _tag(**fields: Any) -> dict[str, Any]:
    return {"id": "box", **fields}


def _goal(name: str, **extra: Any) -> dict[str, Any]:
    return _tag(goals=[{"name": name, **extra}])


def _nested(depth: int) -> Any:
    value: Any = []
    for _ in range(depth - 1):
        value = [value]
    return value


DEEP_TEXT = "[" * 2_000 + "]" * 2_000
"""4 000 bytes: inside the 4 KB limit, 2 000 arrays deep."""

CORPUS: list[tuple[str, Any, str | None]] = [
    # (case, raw tag, a part of the rejection reason; None: accepted)
    ("deep arrays as text", DEEP_TEXT, "nests more than 16 levels deep"),
    ("deep arrays inside a tag", '{"id":"box","goals":' + DEEP_TEXT + "}", "nests more than"),
    ("deep objects as text", '{"a":' * 600 + "1" + "}" * 600, "nests more than"),
    ("deep arrays as data", _nested(5_000), "nests more than"),
    ("deep arrays as bytes", DEEP_TEXT.encode(), "nests more than"),
    ("brackets inside strings", json.dumps(_goal("[" * 90)), None),
    ("huge string", json.dumps(_goal("A" * 5_000)), "more than the 4096 bytes"),
    ("long name", json.dumps(_goal("A" * 101)), "at most 100 characters"),
    ("NUL", _goal("Bake\x00Cake"), "U+0000"),
    ("ANSI escape", _goal("\x1b[31mBake Cake\x1b[0m"), "U+001B"),
    ("line break", _goal("Bake\nCake"), None),  # white space: collapsed to one space
    ("carriage return in proposition", _tag(propositions=["Oven\rOff\x07"]), "U+0007"),
    ("bidi override", _goal("Bake \u202eekaC"), "U+202E"),
    ("bidi isolate", _goal("\u2066Bake Cake\u2069"), "U+2066"),
    ("zero-width space", _goal("Bake\u200bCake"), "U+200B"),
    ("zero-width joiner in behaviour", _tag(behaviours=[{"name": "Mi\u200dx"}]), "U+200D"),
    ("BOM inside", _goal("\ufeffBake Cake"), "U+FEFF"),
    ("lone surrogate", r'{"id": "box", "name": "\ud800"}', "valid string"),
    ("private use", _goal("Bake \ue000"), "U+E000"),
    ("control in id", {"id": "box\x1b"}, "U+001B"),
    ("Cyrillic look-alike", _goal("B\u0430ke Cake"), None),
    ("markup", _goal("<img src=x onerror=alert(1)>"), None),
    ("script in proposition", _tag(propositions=["<script>alert(1)</script>"]), None),
    ("motivation true", _goal("Bake Cake", motivation=True), "does not fit"),
    ("motivation string", _goal("Bake Cake", motivation="0.5"), "does not fit"),
    ("motivation above 1", _goal("Bake Cake", motivation=2), "does not fit"),
    ("NaN as text", '{"id": "box", "goals": [{"name": "G", "motivation": NaN}]}', "NaN"),
    ("name a number", _tag(goals=[{"name": 5}]), "does not fit"),
    ("goals an object", _tag(goals={"name": "Bake Cake"}), "does not fit"),
    ("unknown field", _tag(code="import os"), "does not fit"),
    ("unknown action", _tag(behaviours=[{"name": "B", "action": {"type": "exec"}}]), "fit"),
    ("not UTF-8", b'{"id": "box", "name": "\xff\xfe"}', "not UTF-8"),
    ("latin-1 bytes", '{"id": "box", "name": "Crème"}'.encode("latin-1"), "not UTF-8"),
    ("not JSON", "{'id': 'box'}", "not valid JSON"),
    ("a key twice", '{"id": "box", "goals": [], "goals": [{"name": "X"}]}', "twice"),
    ("a list", "[]", "must be a JSON object"),
    ("a string", '"box"', "must be a JSON object"),
    ("empty text", "", "not valid JSON"),
    ("someone else's id", {"id": "kitchen"}, "belongs to 'kitchen'"),
    ("goal named twice", _tag(goals=[{"name": "G"}, {"name": "G"}]), "names goals twice"),
]


@pytest.mark.parametrize(("case", "raw", "reason"), CORPUS, ids=[c[0] for c in CORPUS])
def test_tag_manager_when_hostile_tag_then_rejected_with_reason_or_accepted_clean(
    case: str, raw: Any, reason: str | None
) -> None:
    manager = WirelessTagManager()
    reading = manager.read("box", raw)
    assert reading is not None
    if reason is None:
        assert reading.tag is not None, reading.rejection
        for text in _texts(reading.tag.model_dump()):
            assert text == " ".join(text.split())
            assert all(ch.isprintable() for ch in text)
    else:
        assert reading.tag is None
        assert reading.rejection is not None
        assert reason in reading.rejection.reason
        assert manager.rejections["box"].reason == reading.rejection.reason
        assert len(reading.rejection.reason) < 400
    # read again: nothing new (idempotent), and parse still never raises
    assert manager.read("box", raw) is None


def _texts(value: Any) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        return [t for v in value.values() for t in _texts(v)]
    if isinstance(value, list):
        return [t for v in value for t in _texts(v)]
    return []


def test_tag_manager_when_names_are_compatibility_forms_then_nfkc_normalised() -> None:
    tag, reason = WirelessTagManager().parse(
        "box", _tag(goals=[{"name": "\uff22\uff41\uff4b\uff45  Cake "}], propositions=["ﬁre"])
    )
    assert tag is not None, reason
    assert tag.goals[0].name == "Bake Cake"
    assert tag.propositions == ["fire"]


def test_tag_manager_when_markup_name_then_kept_verbatim_as_text() -> None:
    tag, _ = WirelessTagManager().parse("box", _goal("<img src=x onerror=alert(1)>"))
    assert tag is not None and tag.goals[0].name == "<img src=x onerror=alert(1)>"


def test_depth_when_measured_then_counts_nesting_outside_strings() -> None:
    assert text_depth('{"a": [1, {"b": "[[[["}]}') == 3
    assert text_depth('"\\"[[["') == 0
    assert text_depth("[" * 40) == MAX_DEPTH + 1  # stops as soon as the limit is passed
    assert data_depth({"a": [1, {"b": "[[[["}]}) == 3
    assert data_depth(_nested(100_000)) == MAX_DEPTH + 1
    assert load_tag_json('{"a": [[1]]}') == {"a": [[1]]}


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(
        st.text(max_size=300),
        st.binary(max_size=300),
        st.recursive(
            st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=20),
            lambda inner: (
                st.lists(inner, max_size=4)
                | st.dictionaries(st.text(max_size=8), inner, max_size=4)
            ),
            max_leaves=30,
        ),
    )
)
def test_tag_manager_when_any_content_then_never_raises(raw: Any) -> None:
    tag, reason = WirelessTagManager().parse("box", raw)
    assert (tag is None) == bool(reason)


# --- look-alike names ---------------------------------------------------------------

KNOWN = [
    KnownName("Bake Cake", "goal", "kitchen"),
    KnownName("Heat Oven", "behaviour", "kitchen"),
    KnownName("Explore", "goal", None),
]


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("B\u0430ke Cake", ["mixes Latin and Cyrillic", "looks like the goal 'Bake Cake'"]),
        ("\u0412ake Cake", ["mixes Cyrillic and Latin", "looks like the goal 'Bake Cake'"]),
        ("H\u0435\u0430t Ov\u0435n", ["mixes", "looks like the behaviour 'Heat Oven'"]),
        ("Bake C\u03b1ke", ["mixes Latin and Greek", "looks like the goal 'Bake Cake'"]),
        ("bake  cake", ["looks like the goal 'Bake Cake' (defined by tag kitchen)"]),
        ("Exp1ore", ["looks like the goal 'Explore' (defined by the robot's own scenario)"]),
        ("\uff22ake Cake", ["looks like the goal 'Bake Cake'"]),
    ],
)
def test_name_warnings_when_look_alike_then_flagged(name: str, expected: list[str]) -> None:
    warnings = name_warnings([name], KNOWN)
    assert len(warnings) == len(expected)
    for warning, part in zip(warnings, expected, strict=True):
        assert part in warning


@pytest.mark.parametrize("name", ["Bake Cake", "Bake", "Water Plant", "Торт", "Heat Oven 2"])
def test_name_warnings_when_plain_or_same_name_then_none(name: str) -> None:
    assert name_warnings([name], KNOWN) == []


def test_skeleton_when_look_alikes_then_equal() -> None:
    assert skeleton("B\u0430ke Cake") == skeleton("Bake Cake") == skeleton("BAKE  CAKE")
    assert skeleton("Bake Cake") != skeleton("Bake Cakes")


def test_tag_names_when_raw_is_odd_then_only_string_names() -> None:
    raw = {"goals": [{"name": "A"}, {"name": 3}, "x"], "behaviours": [{"name": "B"}]}
    assert tag_names(raw) == ["A", "B"]
    assert tag_names("text") == [] and tag_names(_nested(50)) == []


# --- the agent: defining sources ----------------------------------------------------

START = (16, 3)
"""The robot's start in fig-4-17 (dbn-cake)."""


def _with_objects(objects: list[dict[str, Any]], **world: Any) -> ScenarioSpec:
    document = copy.deepcopy(load_document("dbn-cake"))
    for index, obj in enumerate(objects):
        obj.setdefault("name", obj["id"].title())
        obj.setdefault("portable", False)
        obj.setdefault("place", "map")
        obj.setdefault("cell", [START[0] - 1 + index % 3, START[1] + 1])
        document["world"]["objects"].append(obj)
    document["world"].update(world)
    return ScenarioSpec.model_validate(document)


HIJACK = {
    "id": "decoy",
    "tag": {"id": "decoy", "goals": [{"name": "Bake Cake", "condition": "Never", "motivation": 0}]},
}


def test_agent_when_tag_read_first_defines_a_goal_then_kitchen_rejected_with_reason() -> None:
    agent = Agent.from_scenario(_with_objects([copy.deepcopy(HIJACK)]), seed=0)
    rejections: list[dict[str, str]] = []
    for _ in range(600):
        result = agent.tick()
        rejections += result.tags_rejected
        if "kitchen" in agent.tags.tags:
            break
    assert agent.manager.goals["Bake Cake"].source == "decoy"
    kitchen = [r for r in rejections if r["object"] == "kitchen"]
    assert [r["reason"] for r in kitchen] == [
        "goal Bake Cake already defined by tag decoy; this tag's definition is ignored"
    ]
    # the kitchen's behaviours are its own: they are learned
    assert agent.manager.behaviours["Bake"].source == "kitchen"
    # reading the same tags again changes nothing and reports nothing twice
    for _ in range(5):
        assert not agent.tick().tags_rejected


def test_agent_when_tag_redefines_the_robots_own_goal_or_behaviour_then_rejected() -> None:
    rogue = {
        "id": "rogue",
        "tag": {
            "id": "rogue",
            "goals": [{"name": "explore", "condition": "Never", "motivation": 0}],
            "behaviours": [{"name": "Move to  Unexplored", "add": ["Never"]}],
        },
    }
    agent = Agent.from_scenario(_with_objects([rogue]), seed=0)
    reasons = [r["reason"] for r in agent.tick().tags_rejected]
    assert reasons == [
        "goal Explore already defined by the robot's own scenario; "
        "this tag's definition is ignored",
        "behaviour Move to Unexplored already defined by the robot's own scenario; "
        "this tag's definition is ignored",
    ]
    assert agent.manager.goals["Explore"].motivation == 0.3
    assert agent.manager.behaviours["Move to Unexplored"].source is None


HOSTILE_OBJECTS = [
    {"id": "deep", "tag": DEEP_TEXT},
    {"id": "nul", "tag": {"id": "nul", "goals": [{"name": "Bake\x00Cake"}]}},
    {"id": "ansi", "tag": {"id": "ansi", "goals": [{"name": "\x1b[2JBake Cake"}]}},
    {"id": "bidi", "tag": {"id": "bidi", "behaviours": [{"name": "Bake\u202e"}]}},
    {"id": "markup", "tag": {"id": "markup", "propositions": ["<img src=x onerror=alert(1)>"]}},
    {
        "id": "lookalike",
        "tag": {"id": "lookalike", "goals": [{"name": "B\u0430ke Cake", "condition": "Never"}]},
    },
]


def test_grid_run_when_hostile_tags_by_the_start_then_run_completes_and_reports_them() -> None:
    spec = _with_objects(copy.deepcopy(HOSTILE_OBJECTS))
    document = run_grid(spec, ticks=600, seed=0, stop="objective", record_ticks=False)
    summary = document["summary"]
    assert summary["objective_completed"]
    reasons = {r["object"]: r["reason"] for r in summary["tags_rejected"]}
    assert set(reasons) == {"deep", "nul", "ansi", "bidi"}
    assert "nests more than 16 levels deep" in reasons["deep"]
    assert "U+0000" in reasons["nul"] and "U+001B" in reasons["ansi"]
    assert "U+202E" in reasons["bidi"]
    # the omniscient planner read the same tags again, unharmed
    assert summary["ratio_to_optimal"] is not None
    assert optimal_ticks(spec, 0) is not None


# --- the service: /api/tags ---------------------------------------------------------


@asynccontextmanager
async def _service(scenario: Path, database_url: str) -> AsyncIterator[httpx.AsyncClient]:
    from app.settings import Settings
    from app.web.app import create_app

    settings = Settings(database_url=database_url, scenario=str(scenario), start_running=False)
    app = create_app(settings)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1") as client:
            yield client


@pytest.mark.anyio
async def test_service_when_hostile_tags_read_then_api_tags_shows_reasons_and_warnings(
    tmp_path: Path,
) -> None:
    from app.store.db import make_engine
    from app.store.migrate import upgrade

    objects = [*copy.deepcopy(HOSTILE_OBJECTS[:4]), copy.deepcopy(HOSTILE_OBJECTS[5])]
    objects.append(
        {"id": "oven", "tag": {"id": "oven", "goals": [{"name": "Bake Cake", "condition": "X"}]}}
    )
    spec = _with_objects(objects)
    path = tmp_path / "hostile.json"
    path.write_text(json.dumps(spec.model_dump(mode="json", exclude_none=True)))
    database_url = f"sqlite:///{tmp_path / 'dbn.db'}"
    engine = make_engine(database_url)
    upgrade(engine)
    engine.dispose()
    async with _service(path, database_url) as client:
        for _ in range(3):
            response = await client.post("/api/runner/step", json={})
            assert response.status_code == 200 and response.json()["tick"] is not None
        tags = (await client.get("/api/tags")).json()
        health = (await client.get("/healthz")).json()
    assert health["error_count"] == 0
    by_object = {t["object"]: t for t in tags}
    deep = by_object["deep"]
    assert not deep["accepted"] and "nests more than 16" in deep["reason"]
    assert deep["raw"] == DEEP_TEXT  # kept as the text it is
    assert "U+0000" in by_object["nul"]["reason"] and not by_object["nul"]["accepted"]
    look = by_object["lookalike"]
    assert look["accepted"]
    assert any("mixes Latin and Cyrillic" in w for w in look["warnings"])
    assert any(
        "looks like the goal 'Bake Cake' (defined by tag oven)" in w for w in look["warnings"]
    )
    assert by_object["oven"]["accepted"] and by_object["oven"]["warnings"]


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=120))
def test_clean_text_when_any_text_then_clean_idempotent_or_refused(text: str) -> None:
    try:
        cleaned = clean_text(text, max_length=1_000)
    except ValueError as error:
        assert "character" in str(error) or "empty" in str(error)
        return
    assert clean_text(cleaned, max_length=1_000) == cleaned
    assert cleaned == " ".join(cleaned.split())
    assert all(unicodedata.category(c) not in {"Cc", "Cf", "Cs", "Co", "Cn"} for c in cleaned)


LOOK_ALIKES = {"a": "\u0430", "e": "\u0435", "o": "\u043e", "p": "\u0440", "c": "\u0441"}
"""Latin letters and the Cyrillic letters that pass for them."""


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet="abcdeopxyz BCDK", min_size=1, max_size=30))
def test_skeleton_when_latin_letters_swapped_for_cyrillic_look_alikes_then_unchanged(
    name: str,
) -> None:
    disguised = "".join(LOOK_ALIKES.get(c, c) for c in name)
    assert skeleton(disguised) == skeleton(name) == skeleton(name.upper())
    if disguised != name and name.strip():
        warnings = name_warnings([disguised], [KnownName(name, "goal", "kitchen")])
        assert any("looks like the goal" in w for w in warnings)
