"""Scenario loading, validation and `--set` overrides."""

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from app.scenarios.build import network_from_spec
from app.scenarios.loader import ScenarioError, apply_overrides, builtin_names, load_scenario
from app.scenarios.schema import ScenarioSpec, json_schema

SMALL = {
    "name": "small",
    "strategy": "maes",
    "params": {"theta": 5},
    "state": ["A"],
    "goals": [{"name": "C", "motivation": 1}],
    "behaviours": [
        {"name": "one", "preconditions": ["A"], "add": ["B"]},
        {"name": "two", "preconditions": ["B"], "add": ["C"], "delete": ["A"]},
    ],
}


def write(tmp_path: Path, document: dict[str, object]) -> str:
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(document))
    return str(path)


def test_load_scenario_when_path_given_then_validated_spec(tmp_path: Path) -> None:
    spec = load_scenario(write(tmp_path, SMALL))
    assert spec.name == "small"
    assert spec.params.theta == 5
    assert spec.params.gamma == 70.0  # engine default kept
    assert [b.name for b in spec.behaviours] == ["one", "two"]


def test_apply_overrides_when_dotted_paths_then_values_parsed_as_json() -> None:
    doc = apply_overrides(
        SMALL,
        ["params.theta=10", "options.merge=false", "goals.0.motivation=0.5", "description=hi"],
    )
    assert doc["params"]["theta"] == 10
    assert doc["options"]["merge"] is False
    assert doc["goals"][0]["motivation"] == 0.5
    assert doc["description"] == "hi"
    assert SMALL["params"] == {"theta": 5}  # the original is untouched


def test_apply_overrides_when_list_index_out_of_range_then_clear_error() -> None:
    with pytest.raises(ValueError, match="not an index"):
        apply_overrides(SMALL, ["goals.3.motivation=1"])


def test_apply_overrides_when_no_equals_sign_then_error() -> None:
    with pytest.raises(ValueError, match="KEY=VALUE"):
        apply_overrides(SMALL, ["params.theta"])


def test_load_scenario_when_override_breaks_schema_then_error_names_file_and_path(
    tmp_path: Path,
) -> None:
    path = write(tmp_path, SMALL)
    with pytest.raises(ScenarioError) as error:
        load_scenario(path, ["goals.0.motivation=-1"])
    assert error.value.ref == path
    assert error.value.problems[0][0] == "goals.0.motivation"
    assert str(error.value).startswith(f"{path}: goals.0.motivation: ")


def test_scenario_spec_when_unknown_key_then_rejected() -> None:
    with pytest.raises(ValidationError, match="colour"):
        ScenarioSpec.model_validate({**SMALL, "colour": "red"})


def test_scenario_spec_when_duplicate_behaviours_then_rejected() -> None:
    doc = {**SMALL, "behaviours": [SMALL["behaviours"][0], SMALL["behaviours"][0]]}  # type: ignore[index]
    with pytest.raises(ValidationError, match="duplicate behaviour names"):
        ScenarioSpec.model_validate(doc)


def test_load_scenario_when_unknown_name_then_lists_builtins() -> None:
    with pytest.raises(FileNotFoundError, match="built-ins"):
        load_scenario("no-such-scenario")


def test_builtin_scenarios_when_loaded_then_all_validate() -> None:
    names = builtin_names()
    for name in names:
        assert load_scenario(name).name


def test_json_schema_when_printed_then_names_every_top_level_key() -> None:
    properties = json_schema()["properties"]
    for key in (
        "name",
        "description",
        "strategy",
        "params",
        "options",
        "state",
        "goals",
        "behaviours",
        "links",
    ):
        assert key in properties


def test_json_schema_when_printed_then_or_entries_described_and_bounded() -> None:
    defs = json_schema()["$defs"]
    for name in ("AnyOfSpec", "TagAnyOf"):
        alternatives = defs[name]["properties"]["any"]
        assert (alternatives["minItems"], alternatives["maxItems"]) == (1, 8)
    for behaviour, entry in (("BehaviourSpec", "AnyOfSpec"), ("TagBehaviour", "TagAnyOf")):
        items = defs[behaviour]["properties"]["preconditions"]["items"]["anyOf"]
        assert {"$ref": f"#/$defs/{entry}"} in items


def test_load_scenario_when_or_entry_then_behaviour_built_with_it(tmp_path: Path) -> None:
    document = json.loads(json.dumps(SMALL))
    document["behaviours"][1]["preconditions"] = [{"any": ["B", "D"]}]
    net = network_from_spec(load_scenario(write(tmp_path, document)))
    two = next(b for b in net.behaviours if b.name == "two")
    assert two.pre_entries == (frozenset({"b", "d"}),)


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"any": []}, "at least 1"),
        ({"any": [f"P{i}" for i in range(9)]}, "at most 8"),
        ({"all": ["B"]}, "all"),
    ],
)
def test_load_scenario_when_or_entry_malformed_then_error_names_the_path(
    tmp_path: Path, entry: dict[str, object], message: str
) -> None:
    document = json.loads(json.dumps(SMALL))
    document["behaviours"][1]["preconditions"] = [entry]
    with pytest.raises(ScenarioError) as caught:
        load_scenario(write(tmp_path, document))
    assert "behaviours.1.preconditions.0" in str(caught.value)
    assert message in str(caught.value)
