"""Worlds nobody tuned for (issue 7, item 10): five built-in grid worlds in new domains.

The quick tests check what each world is built to test on one seed; the slow ones sweep 50
seeds (`dbn sweep NAME --seeds 50`) and hold every world to the 95 % target. The two trap
worlds (an order with one hand, an impossible goal) reach it through failed goals: the
goal that makes no progress leaves the network, so the robot gets out of the loop.
"""

from __future__ import annotations

import pytest

from app.experiments.grid_run import optimal_ticks, run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import builtin_names, load_scenario
from app.scenarios.schema import ScenarioSpec

NEW_WORLDS = [
    "garden-repot",
    "office-impossible",
    "workshop-priorities",
    "warehouse-slippery",
    "lab-broken-tag",
]
ACHIEVABLE = ["workshop-priorities", "warehouse-slippery", "lab-broken-tag"]


@pytest.mark.parametrize("name", NEW_WORLDS)
def test_new_world_when_loaded_then_dbn_cake_configuration_and_its_own_sweep_documented(
    name: str,
) -> None:
    assert name in builtin_names()
    spec = load_scenario(name)
    cake = load_scenario("dbn-cake")
    assert (spec.strategy, spec.params, spec.options) == (cake.strategy, cake.params, cake.options)
    assert spec.world is not None and spec.world["placement"] == "random"
    assert spec.world["map"] not in {"fig-4-17", "fig-5-1-multigoal"}
    assert spec.expected is not None
    assert spec.expected["sweep"]["command"] == f"dbn sweep {name} --seeds 50 --json"
    assert "What it tests" in spec.description


def test_lab_when_sample_tag_off_schema_then_rejected_and_assay_run_from_the_notebook() -> None:
    spec = load_scenario("lab-broken-tag")
    result = run_grid(spec, ticks=None, seed=0, stop="objective", record_ticks=False)
    summary = result["summary"]
    assert summary["objective_completed"]
    [rejection] = summary["tags_rejected"]
    assert rejection["object"] == "sample"
    assert rejection["reason"].startswith("tag does not fit the tag format: behaviours")


def test_warehouse_when_crate_slippery_then_faults_counted_and_order_shipped() -> None:
    summary = run_grid(load_scenario("warehouse-slippery"), ticks=None, seed=0, stop="objective")[
        "summary"
    ]
    assert summary["objective_completed"]
    assert summary["faults"]["action_failure"] > 0


def test_office_when_toner_missing_then_invoice_has_an_optimum_and_printing_none() -> None:
    spec = load_scenario("office-impossible")
    assert optimal_ticks(spec, 0) is not None
    document = spec.model_dump(mode="json")
    document["world"]["objective"] = ["Print Report"]
    assert optimal_ticks(ScenarioSpec.model_validate(document), 0) is None


def test_garden_when_an_item_is_taken_too_early_then_its_tag_teaches_put_down() -> None:
    spec = load_scenario("garden-repot")
    assert optimal_ticks(spec, 0) is not None
    assert spec.world is not None
    for obj in spec.world["objects"]:
        if obj.get("portable", True):
            actions = [b.get("action") or {} for b in obj["tag"]["behaviours"]]
            assert {"type": "put_down", "target": obj["name"]} in actions


@pytest.mark.slow
@pytest.mark.parametrize("name", ACHIEVABLE)
def test_achievable_world_when_50_random_placements_then_at_least_95_percent(name: str) -> None:
    result = sweep(load_scenario(name), range(50))
    assert result["success_rate"] >= 0.95
    if name == "warehouse-slippery":
        assert all(r["faults"]["action_failure"] > 0 for r in result["per_seed"])
    if name == "workshop-priorities":
        assert all(len(r["completed_goals"]) >= 3 for r in result["per_seed"] if r["success"])


@pytest.mark.slow
def test_garden_repot_when_50_random_placements_then_at_least_95_percent_and_no_run_stuck() -> None:
    result = sweep(load_scenario("garden-repot"), range(50))
    assert result["success_rate"] >= 0.95
    assert result["failed_runs"] == {"stuck": 0, "progressing": 0}
    # where the fertiliser went in too early, the goal failed, left the network and was
    # retried: the loop is broken by failing, not by luck
    looped = [r for r in result["per_seed"] if r["stuck"]["detected"]]
    assert all(r["success"] and r["failed_goals"] == ["Repot Plant"] for r in looped)


@pytest.mark.slow
def test_office_impossible_when_50_random_placements_then_invoice_filed_and_printing_failed() -> (
    None
):
    result = sweep(load_scenario("office-impossible"), range(50))
    assert result["success_rate"] >= 0.95
    runs = result["per_seed"]
    assert not any("Print Report" in r["completed_goals"] for r in runs)
    assert sum("Print Report" in r["failed_goals"] for r in runs) >= len(runs) // 2
