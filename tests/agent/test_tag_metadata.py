"""Tag metadata (§6.5.4, §7.3 item 6): maker, version, expiry and free keys on a tag."""

from __future__ import annotations

import re
from datetime import UTC, datetime
from typing import Any

import pytest

from app.agent.tags import Clock, WirelessTagManager, metadata_view, version_key


def tag(version: Any = None, maker: str | None = "PrintCo", **meta: Any) -> dict[str, Any]:
    metadata: dict[str, Any] = {**meta}
    if maker is not None:
        metadata["maker"] = maker
    if version is not None:
        metadata["version"] = version
    return {
        "id": "printer",
        "metadata": metadata,
        "behaviours": [{"name": f"Print v{version}", "add": ["Report Printed"]}],
    }


@pytest.mark.parametrize(
    ("version", "key"),
    [(2, (2, 0, 0)), ("2", (2, 0, 0)), ("1.10", (1, 10, 0)), ("1.2.3", (1, 2, 3)), (0, (0, 0, 0))],
)
def test_version_key_when_integer_or_dotted_then_major_minor_patch(
    version: int | str, key: tuple[int, int, int]
) -> None:
    assert version_key(version) == key


def test_version_key_when_compared_then_numeric_not_textual() -> None:
    assert version_key("1.10") > version_key("1.9")
    assert version_key(2) > version_key("1.99.99")
    assert version_key("2.0") == version_key(2)


def test_metadata_when_free_keys_then_accepted_kept_and_shown() -> None:
    reading = WirelessTagManager().read("printer", tag("1.0", colour="grey", weight_kg=12.5))
    assert reading is not None and reading.tag is not None
    assert reading.tag.metadata is not None
    assert reading.tag.metadata.free() == {"colour": "grey", "weight_kg": 12.5}
    view = metadata_view(tag("1.0", colour="grey"))
    assert view == {"maker": "PrintCo", "version": "1.0", "colour": "grey"}
    assert metadata_view({"id": "x"}) is None
    assert metadata_view({"id": "x", "metadata": {"version": "one"}}) is None


@pytest.mark.parametrize(
    ("metadata", "message"),
    [
        ({"version": True}, "metadata.version"),
        ({"version": "1.2.3.4"}, r"'MAJOR\[\.MINOR\[\.PATCH\]\]'"),
        ({"version": "1.2-beta"}, r"'MAJOR\[\.MINOR\[\.PATCH\]\]'"),
        ({"version": -1}, "from 0"),
        ({"expires": "2019-01-01"}, "no time zone"),
        ({"expires": "tomorrow"}, "not an ISO-8601 time"),
        ({"expires": -3}, "0 or more"),
        ({f"k{i}": i for i in range(9)}, "more than 8 free keys"),
        ({"grip": {"force": 3}}, "text, a number or a flag"),
        ({"note": "x" * 101}, "more than 100 characters"),
        ({"note\u0000": "x"}, "U\\+0000"),
        ({"maker": "A\u200bB"}, "U\\+200B"),
    ],
)
def test_metadata_when_off_schema_then_tag_rejected_with_reason(
    metadata: dict[str, Any], message: str
) -> None:
    reading = WirelessTagManager().read("printer", {"id": "printer", "metadata": metadata})
    assert reading is not None and reading.tag is None and reading.rejection is not None
    assert reading.rejection.reason.startswith("tag does not fit the tag format: metadata")
    assert re.search(message, reading.rejection.reason)


def test_expiry_when_tick_passed_then_ignored_with_reason_and_not_before() -> None:
    manager = WirelessTagManager()
    reading = manager.read("printer", tag(1, expires=10), tick=11)
    assert reading is not None and reading.rejection is not None
    assert reading.rejection.reason == "tag expired at tick 10 (read at tick 11); ignored"
    assert "printer" not in manager.tags
    fresh = WirelessTagManager().read("printer", tag(1, expires=10), tick=10)
    assert fresh is not None and fresh.tag is not None


def test_expiry_when_time_then_compared_to_the_simulated_clock() -> None:
    clock = Clock(datetime(2019, 1, 1, tzinfo=UTC), seconds_per_tick=60.0)
    expires = "2019-01-01T01:00:00+00:00"  # tick 60 at one minute per tick
    at_60 = WirelessTagManager().read("printer", tag(1, expires=expires), tick=60, clock=clock)
    assert at_60 is not None and at_60.tag is not None
    at_61 = WirelessTagManager().read("printer", tag(1, expires=expires), tick=61, clock=clock)
    assert at_61 is not None and at_61.rejection is not None
    assert "simulated time 2019-01-01T01:01:00+00:00" in at_61.rejection.reason


def test_version_when_newer_from_same_maker_then_replaces_the_older() -> None:
    manager = WirelessTagManager()
    manager.read("printer", tag("1.9"))
    reading = manager.read("printer", tag("1.10"))
    assert reading is not None and reading.tag is not None
    assert reading.replaces is not None and reading.replaces.metadata is not None
    assert reading.replaces.metadata.version == "1.9"
    assert manager.tags["printer"].behaviours[0].name == "Print v1.10"


@pytest.mark.parametrize("version", ["1.9", "1.9.0", "1.2"])
def test_version_when_older_or_equal_then_ignored_with_reason(version: str) -> None:
    """Changed content (the same content again is no new reading at all)."""
    manager = WirelessTagManager()
    manager.read("printer", tag("1.9"))
    reading = manager.read("printer", {**tag(version), "propositions": ["Changed"]})
    assert reading is not None and reading.rejection is not None
    assert reading.rejection.reason == (
        f"version {version} of PrintCo's tag is not newer than version 1.9 already read; ignored"
    )
    assert manager.tags["printer"].behaviours[0].name == "Print v1.9"


def test_version_when_other_maker_or_no_version_then_read_without_replacing() -> None:
    manager = WirelessTagManager()
    manager.read("printer", tag("2.0"))
    other = manager.read("printer", tag("1.0", maker="Rival"))
    assert other is not None and other.tag is not None and other.replaces is None
    unversioned = manager.read("printer", tag(None, maker="Rival", colour="red"))
    assert unversioned is not None and unversioned.tag is not None
    assert unversioned.replaces is None


def test_snapshot_when_restored_then_versions_compare_against_the_restored_tag() -> None:
    manager = WirelessTagManager()
    manager.read("printer", tag("3"))
    again = WirelessTagManager()
    again.load_data(manager.to_data())
    reading = again.read("printer", tag("2"))
    assert reading is not None and reading.rejection is not None
