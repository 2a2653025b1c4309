"""The grid scenarios' results (issue 3): the thesis' oscillation and the fix.

The single-seed tests run in well under a second each; the 50-seed sweeps are marked
slow (about 20 s each on this machine).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli import main
from app.experiments.grid_run import optimal_ticks, run_grid
from app.experiments.sweep import sweep
from app.scenarios.loader import load_scenario

KITCHEN_RUN = {"Go to Kitchen"}
INGREDIENT_GOES = {"Go to Sugar", "Go to Eggs", "Go to Flour", "Go to Butter"}


@pytest.mark.parametrize("name", ["exp4-static-thesis", "dbn-cake-thesis"])
@pytest.mark.parametrize("seed", [0, 1])
def test_thesis_configuration_when_run_then_go_to_kitchen_and_an_ingredient_oscillate(
    name: str, seed: int
) -> None:
    summary = run_grid(load_scenario(name), ticks=None, seed=seed, record_ticks=False)["summary"]
    assert not summary["objective_completed"]
    oscillation = summary["oscillation"]
    assert oscillation["detected"] and oscillation["until_end"]
    pair = set(oscillation["behaviours"])
    assert KITCHEN_RUN < pair and len(pair & INGREDIENT_GOES) == 1 and len(pair) == 2
    assert oscillation["switches"] == oscillation["length"] - 1  # every tick switches


@pytest.mark.parametrize("name", ["exp4-static", "dbn-cake"])
def test_best_configuration_when_run_then_cake_baked_without_oscillation(name: str) -> None:
    result = run_grid(load_scenario(name), ticks=None, seed=0)
    summary = result["summary"]
    assert summary["objective_completed"] and "Bake Cake" in summary["completed_goals"]
    assert not summary["oscillation"]["detected"]
    assert summary["ratio_to_optimal"] == summary["objective_tick"] / summary["optimal_ticks"]
    assert summary["ratio_to_optimal"] > 1
    order = [t["selected"] for t in result["ticks"]]
    baked = order.index("Bake")
    assert order.index("Add Mix to Tin") < baked
    assert {"Add Sugar", "Add Eggs", "Add Flour", "Add Butter", "Line Cake Tin"} <= set(
        order[:baked]
    )


def test_multigoal_when_run_then_every_goal_completed() -> None:
    summary = run_grid(load_scenario("dbn-multigoal"), ticks=None, seed=0)["summary"]
    assert {"Water Plant", "Clean Mess", "Wash Pots"} <= set(summary["completed_goals"])
    assert summary["ratio_to_optimal"] is not None and summary["ratio_to_optimal"] >= 1


def test_optimal_ticks_when_same_seed_then_same_and_positive() -> None:
    spec = load_scenario("dbn-cake")
    assert optimal_ticks(spec, 2) == optimal_ticks(spec, 2)
    assert optimal_ticks(spec, 2) == optimal_ticks(load_scenario("exp4-static"), 2)
    value = optimal_ticks(spec, 2)
    assert value is not None and 12 < value < 200  # at least the 12 recipe steps


def test_run_grid_when_same_seed_then_identical_documents() -> None:
    spec = load_scenario("dbn-cake")
    first = run_grid(spec, ticks=150, seed=5)
    assert first == run_grid(spec, ticks=150, seed=5)
    json.dumps(first, allow_nan=False)


def test_cli_when_run_with_json_and_plot_then_grid_fields_and_png_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    png = tmp_path / "run.png"
    assert (
        main(
            [
                "run",
                "dbn-cake-thesis",
                "--seed",
                "0",
                "--ticks",
                "160",
                "--json",
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    document = json.loads(capsys.readouterr().out)
    assert {"tick", "selected", "energies", "state", "position", "path", "learned"} <= set(
        document["ticks"][0]
    )
    assert {"oscillation", "ratio_to_optimal", "all_goals_completed"} <= set(document["summary"])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_when_sweep_with_json_then_summary_keys_and_no_progress_off_a_terminal(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["sweep", "dbn-multigoal", "--seeds", "2", "--json"]) == 0
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert set(document) == {
        "runs",
        "success_rate",
        "ticks_median",
        "ticks_p90",
        "ratio_to_optimal_median",
        "oscillations",
        "per_seed",
        "failed_runs",
        "motivation_order",
        "agent",
    }
    assert document["runs"] == 2 and document["success_rate"] == 1.0
    assert [r["seed"] for r in document["per_seed"]] == [0, 1]
    assert document["failed_runs"] == {"stuck": 0, "progressing": 0}
    assert document["agent"] == "network"
    assert captured.err == ""  # no progress bar off a terminal


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dbn-cake", "exp4-static"])
def test_best_configuration_when_50_random_placements_then_bakes_in_at_least_95_percent(
    name: str,
) -> None:
    result = sweep(load_scenario(name), range(50), progress=None)
    assert result["success_rate"] >= 0.95
    assert result["oscillations"] == 0


@pytest.mark.slow
def test_multigoal_when_50_random_placements_then_all_goals_in_every_run() -> None:
    result = sweep(load_scenario("dbn-multigoal"), range(50), progress=None)
    assert result["success_rate"] == 1.0
