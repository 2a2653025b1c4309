"""Typed options (`OptionsSpec`) and the recommended configuration of a scenario that names
no strategy."""

import subprocess
import sys

import pytest
from pydantic import ValidationError

from app.engine.vocabulary import LinkType, ResetPolicy, Strategy
from app.scenarios.loader import ScenarioError, load_scenario
from app.scenarios.options import (
    RECOMMENDED_OPTIONS,
    RECOMMENDED_PARAMS,
    RECOMMENDED_STRATEGY,
    OptionsSpec,
)
from app.scenarios.schema import ScenarioSpec, json_schema

CLOSED = {
    "name": "closed",
    "state": ["A"],
    "goals": [{"name": "B"}],
    "behaviours": [{"name": "make B", "preconditions": ["A"], "add": ["B"]}],
}


def test_options_when_name_misspelt_then_error_names_it_and_suggests_the_known_one() -> None:
    with pytest.raises(ValidationError) as error:
        OptionsSpec.model_validate({"comitment": 1})
    message = str(error.value)
    assert "'comitment'" in message
    assert "did you mean 'commitment'?" in message
    assert "relevance" in message  # the allowed names are listed


def test_options_when_name_unlike_any_then_no_suggestion_but_allowed_names() -> None:
    with pytest.raises(ValidationError) as error:
        OptionsSpec.model_validate({"zzzz": 1})
    assert "did you mean" not in str(error.value)
    assert "allowed: avoid_traps, backend, commitment" in str(error.value)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("commitment", True),
        ("commitment", "1"),
        ("commitment", -1),
        ("motivation_scale", 0),
        ("relevance", "true"),
        ("relevance", 1),
        ("merge", "yes"),
        ("max_packet_hops", 1.5),
        ("reset", "sometimes"),
        ("link_order", ["sideways"]),
        ("divide_by_m_goal", "half"),
        ("environment_weights", {"X": -1.0}),
        ("commitment", float("inf")),
    ],
)
def test_options_when_wrong_type_or_range_then_error_names_the_key(key: str, value: object) -> None:
    with pytest.raises(ValidationError) as error:
        OptionsSpec.model_validate({key: value})
    assert key in str(error.value)


def test_options_when_valid_then_as_dict_holds_only_what_was_set_as_json() -> None:
    options = OptionsSpec.model_validate(
        {"reset": "all", "link_order": "successor, predecessor", "commitment": 2}
    )
    assert options.reset is ResetPolicy.ALL
    assert options.link_order == [LinkType.SUCCESSOR, LinkType.PREDECESSOR]
    assert options.as_dict() == {
        "reset": "all",
        "link_order": ["successor", "predecessor"],
        "commitment": 2.0,
    }


def test_scenario_when_no_strategy_then_recommended_configuration() -> None:
    spec = ScenarioSpec.model_validate(CLOSED)
    assert spec.strategy is RECOMMENDED_STRATEGY is Strategy.PACKETS
    assert spec.params.model_dump() == {**spec.params.model_dump(), **RECOMMENDED_PARAMS}
    assert spec.options.as_dict() == OptionsSpec.model_validate(RECOMMENDED_OPTIONS).as_dict()


def test_scenario_when_no_strategy_but_some_params_then_laid_over_recommended() -> None:
    spec = ScenarioSpec.model_validate(
        {**CLOSED, "params": {"theta": 12}, "options": {"commitment": 0}}
    )
    assert spec.strategy is Strategy.PACKETS
    assert spec.params.theta == 12
    assert spec.params.gamma == RECOMMENDED_PARAMS["gamma"]
    assert spec.options.commitment == 0
    assert spec.options.relevance is True


def test_scenario_when_strategy_named_then_engine_defaults_for_the_rest() -> None:
    spec = ScenarioSpec.model_validate({**CLOSED, "strategy": "maes"})
    assert spec.strategy is Strategy.MAES
    assert spec.params.gamma == 70.0
    assert spec.options.as_dict() == {}


def test_builtins_when_best_configuration_then_it_is_the_default_and_thesis_ones_explicit() -> None:
    recommended = OptionsSpec.model_validate(RECOMMENDED_OPTIONS).as_dict()
    for name in ("dbn-cake", "dbn-multigoal", "exp4-static", "user-interaction"):
        assert load_scenario(name).options.as_dict() == recommended
    for name in ("dbn-cake-thesis", "exp4-static-thesis"):
        options = load_scenario(name).options
        assert options.commitment is None and options.relevance is None


def test_set_override_when_option_misspelt_then_load_fails_with_suggestion() -> None:
    with pytest.raises(ScenarioError, match="options: .*did you mean 'commitment'"):
        load_scenario("dbn-cake", ["options.comitment=1"])
    assert load_scenario("dbn-cake", ["options.commitment=0"]).options.commitment == 0


def test_cli_when_option_misspelt_then_exit_non_zero_naming_it() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "app.cli", "run", "dbn-cake", "--set", "options.comitment=1"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode != 0
    assert "did you mean 'commitment'" in result.stderr


def test_json_schema_when_printed_then_describes_every_option() -> None:
    options = json_schema()["$defs"]["OptionsSpec"]
    assert options["additionalProperties"] is False
    assert {"commitment", "relevance", "link_order", "merge"} <= set(options["properties"])


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("backend", "python"),
        ("negative_activation", "clamp"),
        ("conflict_limit", "link"),
        ("conflictor_n", "all"),
    ],
)
def test_options_when_engine_reading_given_then_typed_and_passed_on(key: str, value: str) -> None:
    assert OptionsSpec.model_validate({key: value}).as_dict() == {key: value}
    with pytest.raises(ValidationError):
        OptionsSpec.model_validate({key: "neither"})
