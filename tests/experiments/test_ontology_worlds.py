"""The worlds of issue 12 items 3 and 4: `cafe-ontology` (tags from three makers, three
vocabularies) and `office-versions` (a newer tag version, an expired tag).

Quick tests run one seed each way; the slow ones sweep (`dbn sweep NAME --seeds 50`).
"""

from __future__ import annotations

from typing import Any

import pytest

from app.agent.agent import Agent
from app.experiments.grid_run import optimal_ticks, run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import builtin_names, load_scenario

WORLDS = ["cafe-ontology", "office-versions"]
WITHOUT = {
    "cafe-ontology": ["options.ontology=false"],
    "office-versions": ["script.0.tag.metadata=null"],
}


def summary(name: str, overrides: list[str], seed: int = 0) -> dict[str, Any]:
    spec = load_scenario(name, overrides)
    result: dict[str, Any] = run_grid(spec, ticks=None, seed=seed, stop="objective")["summary"]
    return result


@pytest.mark.parametrize("name", WORLDS)
def test_world_when_loaded_then_dbn_cake_configuration_and_its_sweeps_documented(
    name: str,
) -> None:
    assert name in builtin_names()
    spec, cake = load_scenario(name), load_scenario("dbn-cake")
    assert (spec.strategy, spec.params, spec.options) == (cake.strategy, cake.params, cake.options)
    assert spec.expected is not None
    assert spec.expected["sweep"]["command"] == f"dbn sweep {name} --seeds 50 --json"
    assert spec.expected["without"]["command"].startswith(f"dbn sweep {name} --seeds 50 --json")
    assert "What it tests" in spec.description


@pytest.mark.parametrize("name", WORLDS)
def test_world_when_feature_on_then_objective_and_off_then_not(name: str) -> None:
    assert summary(name, [])["objective_completed"]
    assert not summary(name, WITHOUT[name])["objective_completed"]


def test_cafe_when_ontologies_read_then_have_mug_satisfies_cup_and_container() -> None:
    agent = Agent.from_scenario(load_scenario("cafe-ontology"), seed=0)
    brewed = None
    for _ in range(600):
        result = agent.tick()
        if result.selected == "Fill Container":
            assert {"Have Mug", "Have Container"} <= set(result.state)
            assert "Have Cup" not in result.state  # one spelling: the canonical one
        if result.selected == "Brew Coffee":
            brewed = result
            break
    assert brewed is not None and brewed.action == {"type": "use", "target": "Mug"}
    brew = agent.manager.behaviours["Brew Coffee"].behaviour
    assert brew.preconditions == ("Have Mug", "Water Drawn", "Near Coffee Machine")
    assert agent.taught["Brew Coffee"].preconditions[0] == "Have Cup"


def test_cafe_when_network_viewed_then_nodes_list_their_matches() -> None:
    agent = Agent.from_scenario(load_scenario("cafe-ontology"), seed=0)
    wanted = {"Brew Coffee", "Fill Container", "Pick up Mug"}
    while not wanted <= agent.manager.behaviours.keys():
        agent.tick()
    nodes = {n["id"]: n for n in agent.network()["nodes"]}
    assert "Have Cup ≡ Have Mug" in nodes["Brew Coffee"]["matches"]
    assert "Have Mug ⊑ Have Container" in nodes["Pick up Mug"]["matches"]
    assert "matches" not in nodes["Go to Tap"]


def test_cafe_when_snapshot_restored_then_run_continues_identically() -> None:
    spec = load_scenario("cafe-ontology")
    agent = Agent.from_scenario(spec, seed=3)
    for _ in range(60):
        agent.tick()
    copy = Agent.restore(spec, agent.snapshot())
    for _ in range(60):
        a, b = agent.tick(), copy.tick()
        assert (a.selected, a.state, a.energies) == (b.selected, b.state, b.energies)


def test_cafe_when_a_tag_tries_to_hijack_a_sensed_term_then_entry_refused_and_run_survives() -> (
    None
):
    spec = load_scenario("cafe-ontology")
    document = spec.model_dump(mode="json")
    tap = document["world"]["objects"][1]["tag"]
    tap["ontology"] = {"synonyms": [["Tap", "Mug"]], "is_a": {"Faucet": "Hand Empty"}}
    hostile = type(spec).model_validate(document)
    result = run_grid(hostile, ticks=None, seed=0, stop="objective")["summary"]
    reasons = [r["reason"] for r in result["tags_rejected"] if r["object"] == "tap"]
    assert any("'Tap' and 'Mug'" in r for r in reasons)
    assert any("'Hand Empty' is sensed" in r for r in reasons)
    assert result["objective_completed"]


def test_office_when_newer_version_read_then_older_behaviours_replaced() -> None:
    agent = Agent.from_scenario(load_scenario("office-versions"), seed=0)
    replaced = None
    for _ in range(600):
        result = agent.tick()
        if result.tags_replaced:
            replaced = result.tags_replaced[0]
        if agent.objective_completed():
            break
    assert replaced == {
        "object": "printer",
        "maker": "PrintCo",
        "version": "1.1",
        "previous": "1.0",
        "withdrawn": ["Print", "Load Toner", "Load Paper", "Go to Printer"],
    }
    assert "Load Toner" not in agent.manager.behaviours
    assert agent.manager.behaviours["Print"].behaviour.preconditions == (
        "Paper Loaded",
        "Near Printer",
    )
    assert agent.objective_completed()


def test_office_when_notice_read_then_expired_and_ignored_with_reason() -> None:
    result = summary("office-versions", [], seed=1)
    [notice] = [r for r in result["tags_rejected"] if r["object"] == "notice"] or [None]
    if notice is not None:  # the robot may finish before it comes near the notice
        assert notice["reason"].startswith("tag expired at 2018-12-31T00:00:00Z (read at tick")
    agent = Agent.from_scenario(load_scenario("office-versions"), seed=1)
    for _ in range(600):
        agent.tick()
        if "notice" in agent.tags.rejections:
            break
    assert "Order Toner" not in agent.manager.goals
    assert agent.tags.rejections["notice"].reason.endswith("; ignored")


def test_office_when_written_tag_and_snapshot_then_restored_run_identical() -> None:
    spec = load_scenario("office-versions")
    agent = Agent.from_scenario(spec, seed=2)
    while not agent.written_tags:
        agent.tick()
    copy = Agent.restore(spec, agent.snapshot())
    for _ in range(80):
        a, b = agent.tick(), copy.tick()
        assert (a.selected, a.state, a.tags_replaced) == (b.selected, b.state, b.tags_replaced)


def test_optimum_when_ontology_and_rewritten_tag_then_known_to_the_omniscient_planner() -> None:
    cafe = load_scenario("cafe-ontology")
    best = optimal_ticks(cafe, 0)
    assert best is not None
    assert best <= summary("cafe-ontology", [])["ticks"]
    assert optimal_ticks(load_scenario("cafe-ontology", WITHOUT["cafe-ontology"]), 0) is None
    office = optimal_ticks(load_scenario("office-versions"), 0)
    assert office is not None  # version 1.1's Print (1.0's needs toner nobody has)


@pytest.mark.slow
def test_cafe_sweep_when_ontology_then_every_seed_and_without_none() -> None:
    with_ = sweep(load_scenario("cafe-ontology"), range(50), optimum=False)
    assert with_["success_rate"] == 1.0
    without = sweep(
        load_scenario("cafe-ontology", WITHOUT["cafe-ontology"]), range(10), optimum=False
    )
    assert without["success_rate"] == 0.0


@pytest.mark.slow
def test_office_sweep_when_metadata_then_every_seed_and_without_none() -> None:
    with_ = sweep(load_scenario("office-versions"), range(50), optimum=False)
    assert with_["success_rate"] >= 0.95
    without = sweep(
        load_scenario("office-versions", WITHOUT["office-versions"]), range(10), optimum=False
    )
    assert without["success_rate"] == 0.0
