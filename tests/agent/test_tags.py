"""The wireless tag manager: validation, size bound, reasons, idempotence (§3.2, table 3-1)."""

from __future__ import annotations

import json
from typing import Any

from app.agent.tags import WirelessTagManager


def tag(**extra: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "id": "plant",
        "kind": "plant",
        "name": "Plant",
        "goals": [{"name": "Water Plant", "condition": "Plant Watered", "motivation": 0.8}],
        "behaviours": [
            {
                "name": "Go to Plant",
                "preconditions": ["Plant Found"],
                "add": ["Near Plant"],
                "action": {"type": "go_to", "target": "Plant"},
            }
        ],
        "propositions": ["Plant Dry"],
    }
    return {**base, **extra}


def test_read_when_tag_valid_then_goals_behaviours_and_propositions_parsed() -> None:
    manager = WirelessTagManager()
    reading = manager.read("plant", tag())
    assert reading is not None and reading.rejection is None and reading.tag is not None
    assert reading.tag.goals[0].motivation == 0.8
    assert reading.tag.behaviours[0].action is not None
    assert reading.tag.behaviours[0].action.to_action() == {"type": "go_to", "target": "Plant"}
    assert reading.tag.propositions == ["Plant Dry"]
    assert manager.tags["plant"] == reading.tag


def test_read_when_same_tag_read_twice_then_second_read_gives_nothing() -> None:
    manager = WirelessTagManager()
    assert manager.read("plant", tag()) is not None
    assert manager.read("plant", tag()) is None
    assert manager.read("plant", json.dumps(tag(), sort_keys=True)) is not None  # new content


def test_read_when_tag_larger_than_limit_then_rejected_with_sizes_in_reason() -> None:
    manager = WirelessTagManager(max_bytes=200)
    reading = manager.read("plant", tag())
    assert reading is not None and reading.tag is None and reading.rejection is not None
    assert "more than the 200 bytes a tag may hold" in reading.rejection.reason
    assert manager.rejections["plant"].reason == reading.rejection.reason
    assert manager.read("plant", tag()) is None  # reported once


def test_read_when_text_is_not_json_then_rejected_and_reason_says_so() -> None:
    reading = WirelessTagManager().read("plant", '{"id": "plant", ')
    assert reading is not None and reading.rejection is not None
    assert reading.rejection.reason.startswith("tag is not valid JSON")


def test_read_when_field_has_wrong_type_then_reason_names_the_field() -> None:
    reading = WirelessTagManager().read("plant", tag(behaviours=[{"name": "X", "add": "Y"}]))
    assert reading is not None and reading.rejection is not None
    assert "behaviours.0.add" in reading.rejection.reason


def test_read_when_action_type_unknown_then_rejected() -> None:
    bad = tag(behaviours=[{"name": "Fly", "action": {"type": "teleport"}}])
    reading = WirelessTagManager().read("plant", bad)
    assert reading is not None and reading.rejection is not None
    assert "unknown action type 'teleport'" in reading.rejection.reason


def test_read_when_motivation_out_of_range_or_extra_key_then_rejected() -> None:
    manager = WirelessTagManager()
    high = manager.read("plant", tag(goals=[{"name": "G", "motivation": 2}]))
    assert high is not None and high.rejection is not None
    assert "goals.0.motivation" in high.rejection.reason
    code = manager.read("plant", tag(code="import os"))
    assert code is not None and code.rejection is not None
    assert "code" in code.rejection.reason


def test_read_when_tag_claims_another_object_then_rejected() -> None:
    reading = WirelessTagManager().read("water", tag())
    assert reading is not None and reading.rejection is not None
    assert "belongs to 'plant', but it is on 'water'" in reading.rejection.reason


def test_read_when_tag_is_not_an_object_then_rejected() -> None:
    reading = WirelessTagManager().read("plant", "[1, 2]")
    assert reading is not None and reading.rejection is not None
    assert "must be a JSON object" in reading.rejection.reason


def _door(preconditions: list[Any]) -> dict[str, Any]:
    return tag(
        behaviours=[
            {
                "name": "Open Door",
                "preconditions": preconditions,
                "add": ["Door Open"],
                "action": {"type": "use"},
            }
        ]
    )


def test_read_when_or_entry_then_behaviour_has_alternatives() -> None:
    reading = WirelessTagManager().read("plant", _door([{"any": ["Have Key", "Have Code"]}]))
    assert reading is not None and reading.tag is not None
    behaviour = reading.tag.behaviours[0].to_behaviour()
    assert behaviour.pre_entries == (frozenset({"have key", "have code"}),)
    assert behaviour.precondition_data() == [{"any": ["Have Key", "Have Code"]}]


def test_read_when_or_entry_too_long_or_malformed_then_rejected_with_reason() -> None:
    nine = [f"Have Key {i}" for i in range(9)]
    cases = {
        "long": ([{"any": nine}], "at most 8"),
        "empty": ([{"any": []}], "at least 1"),
        "extra key": ([{"any": ["A"], "all": ["B"]}], "all"),
        "shared": ([{"any": ["A", "B"]}, {"any": ["B", "C"]}], "appears in two"),
    }
    for name, (preconditions, reason) in cases.items():
        reading = WirelessTagManager().read("plant", _door(preconditions))
        assert reading is not None and reading.tag is None, name
        assert reading.rejection is not None and reason in reading.rejection.reason, name


def test_read_when_content_unreadable_then_counted_until_a_good_read_and_kept_in_snapshot() -> None:
    """Each unreadable content of one tag counts (what sends the robot back to read it,
    `agent.READS_AGAIN`); the good content clears the count; snapshots keep it."""
    manager = WirelessTagManager()
    good = json.dumps(tag())
    for n, corrupt in enumerate((good[:40] + "\xff", good[:9], '{"id": 3}'), start=1):
        reading = manager.read("plant", corrupt)
        assert reading is not None and reading.tag is None and reading.unreadable
        assert manager.failed_reads == {"plant": n}
    again = WirelessTagManager()
    again.load_data(json.loads(json.dumps(manager.to_data())))
    assert again.failed_reads == {"plant": 3}
    reading = again.read("plant", good)
    assert reading is not None and reading.tag is not None and not reading.unreadable
    assert again.failed_reads == {}


def test_read_when_tag_expired_or_not_newer_then_rejected_but_not_unreadable() -> None:
    """Reading an expired tag again reads the same: no reason to go back for it."""
    manager = WirelessTagManager()
    expired = tag(metadata={"expires": "2000-01-01T00:00:00Z"})
    reading = manager.read("plant", expired)
    assert reading is not None and reading.tag is None and reading.rejection is not None
    assert not reading.unreadable and manager.failed_reads == {}
