"""`dbn validate`, the JSON paths in scenario errors, exit codes, and the published schema."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from app.cli import EXIT_BAD_INPUT, EXIT_USAGE, main
from app.scenarios.loader import load_scenario
from app.scenarios.schema import json_schema
from app.sim.world import ActionType
from app.validation import validate

MAP = "2222222\n2900042\n2000002\n2006052\n2222222"


def world_document() -> dict[str, Any]:
    box_tag = {
        "id": "box",
        "name": "Box",
        "goals": [{"name": "Box Open"}],
        "behaviours": [
            {
                "name": "Go to Box",
                "add": ["Near Box"],
                "action": {"type": "go_to", "target": "Box"},
            },
            {"name": "Open Box", "preconditions": ["Near Box"], "add": ["Box Open"]},
            {"name": "Dance", "preconditions": ["Music On"], "add": ["Danced"]},
            {
                "name": "Go to Unicorn",
                "add": ["Box Open"],
                "action": {"type": "go_to", "target": "Unicorn"},
            },
        ],
    }
    return {
        "name": "checked",
        "ticks": 50,
        "world": {
            "map": MAP,
            "objects": [
                {"id": "box", "name": "Box", "marker": "4", "tag": box_tag},
                {"id": "lamp", "name": "Lamp", "marker": "5", "tag": "{not json"},
            ],
        },
    }


def write(tmp_path: Path, document: Any, name: str = "scenario.json") -> str:
    path = tmp_path / name
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return str(path)


def test_validate_when_likely_mistakes_then_each_warned_at_its_path(tmp_path: Path) -> None:
    report = validate(write(tmp_path, world_document()))
    assert report.ok and not report.errors
    text = "\n".join(report.warnings)
    tag = "world.objects.0.tag.behaviours"
    assert f"{tag}.2: behaviour 'Dance' serves no goal" in text
    assert f"{tag}.2: precondition 'Music On' of 'Dance' can never become true" in text
    assert f"{tag}.3.action: target 'Unicorn' is no object of this world" in text
    assert "world.objects.1.tag: the robot would reject this tag: tag is not valid JSON" in text
    assert "world.map: marker '6' marks an object no object uses" in text
    assert "'Open Box' serves no goal" not in text  # it adds the goal's condition
    assert "'Near Box'" not in text  # a sensed proposition of the world's objects
    assert len(report.warnings) == 5


def test_validate_when_builtins_then_no_errors() -> None:
    for name in ("dbn-cake", "dbn-cake-thesis", "dbn-multigoal", "bake-cake", "fig-4-8"):
        assert validate(name).errors == []


def test_map_when_marker_unused_then_scenario_loads_and_runs(tmp_path: Path) -> None:
    path = write(tmp_path, world_document())
    assert main(["run", path, "--ticks", "5", "--json"]) == 0


def test_cli_validate_when_only_warnings_then_0_and_strict_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, world_document())
    assert main(["validate", path]) == 0
    assert "warning: world.map" in capsys.readouterr().out
    assert main(["validate", "--strict", path]) == EXIT_BAD_INPUT
    capsys.readouterr()
    assert main(["validate", "--json", path]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["files"][0]["ok"] is True and len(document["files"][0]["warnings"]) == 5


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ('{\n  "name": ', "line 2 column"),
        ("[1, 2]", "a scenario must be a JSON object"),
        (
            json.dumps({"name": "x", "goals": [{"name": "G", "motivation": -1}]}),
            "goals.0.motivation",
        ),
        (json.dumps({"name": "x", "options": {"comitment": 1}}), "options: "),
        (
            json.dumps({"name": "x", "world": {"map": "22\n22", "objects": []}}),
            "world: the map has no robot",
        ),
        (json.dumps({"name": "x", "world": {"map": MAP, "colour": 1}}), "world.colour"),
    ],
)
def test_cli_when_bad_input_file_then_exit_1_naming_file_and_path(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, expected: str
) -> None:
    path = write(tmp_path, content)
    assert main(["run", path]) == EXIT_BAD_INPUT
    message = capsys.readouterr().err
    assert path in message and expected in message
    assert main(["validate", path]) == EXIT_BAD_INPUT
    assert expected in capsys.readouterr().out


def test_cli_when_file_missing_then_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "no/such/file.json"]) == EXIT_BAD_INPUT
    assert "no built-in scenario or file named" in capsys.readouterr().err


def test_cli_when_usage_wrong_then_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "dbn-cake", "--set", "params.theta"]) == EXIT_USAGE
    assert "KEY=VALUE" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stopped:
        main(["run", "dbn-cake", "--no-such-flag"])
    assert stopped.value.code == EXIT_USAGE


def test_schema_when_printed_then_world_objects_tags_and_every_action_described() -> None:
    schema = json_schema()
    defs = schema["$defs"]
    assert schema["properties"]["world"]["anyOf"][0] == {"$ref": "#/$defs/WorldSpec"}
    assert "objects" in defs["WorldSpec"]["properties"]
    assert {"$ref": "#/$defs/WirelessTag"} in defs["ObjectEntry"]["properties"]["tag"]["anyOf"]
    assert defs["Action"]["properties"]["type"]["enum"] == [t.value for t in ActionType]
    for action_type in ActionType:
        assert f"{action_type.value}: " in defs["Action"]["description"]
    assert {"$ref": "#/$defs/Action"} in defs["TagBehaviour"]["properties"]["action"]["anyOf"]


def test_loaded_world_when_valid_then_spec_keeps_raw_world() -> None:
    assert load_scenario("dbn-cake").world is not None


@pytest.mark.parametrize(
    ("rows", "warned"),
    [
        (["1111111", "1900041", "1001006", "1111151"], True),  # rooms drawn with 1: no wall
        (MAP.split("\n"), False),  # walls of 2
        (["#######", "#90004#", "#.....#", "#######"], False),
        (["0000000", "0900040", "0000050"], False),  # an open field meant as one
    ],
)
def test_validate_when_map_edge_all_ones_and_no_wall_then_warned_that_1_is_floor(
    tmp_path: Path, rows: list[str], warned: bool
) -> None:
    document = world_document()
    document["world"]["map"] = "\n".join(rows)
    report = validate(write(tmp_path, document))
    assert report.ok
    hits = [w for w in report.warnings if "1 is floor" in w]
    assert len(hits) == int(warned)
    if warned:
        assert hits[0].startswith("world.map: no wall anywhere")
