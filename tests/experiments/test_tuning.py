"""`dbn tune`: search-space syntax, the lexicographic objective, best parameters as `--set`
strings that reproduce the sweep, seeded samplers, a study shared through SQLite, the plot."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import optuna
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.cli import main
from app.experiments import tuning
from app.scenarios.loader import apply_overrides, load_scenario


def test_parse_dimension_when_each_syntax_then_kind_range_and_choices() -> None:
    assert tuning.parse_dimension("params.theta=5:20") == tuning.Dimension(
        "params.theta", "float", low=5.0, high=20.0
    )
    assert tuning.parse_dimension("params.pi=1:100:log").log is True
    assert tuning.parse_dimension("params.max_iterations=10..200") == tuning.Dimension(
        "params.max_iterations", "int", low=10, high=200
    )
    links = tuning.parse_dimension('options.link_order=["successor"]|["predecessor","successor"]')
    assert links.choices == (["successor"], ["predecessor", "successor"])
    mixed = tuning.parse_dimension("options.reset=all|zero|0.5|true")
    assert mixed.kind == "categorical" and mixed.choices == ("all", "zero", 0.5, True)


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("params.theta", "KEY=SPEC"),
        ("params.theta=20:5", "low end"),
        ("params.theta=0:5:log", "positive"),
        ("params.theta=1.5..4", "whole numbers"),
        ("params.theta=a:b", "not a number"),
        ("params.theta=1:2:3", "expected"),
        ("options.merge=true|true", "repeat"),
    ],
)
def test_parse_dimension_when_malformed_then_clear_error(item: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        tuning.parse_dimension(item)


def test_parse_space_when_key_repeated_then_last_wins() -> None:
    space = tuning.parse_space(["params.theta=1:2", "params.phi=1:3", "params.theta=4:9"])
    assert list(space) == ["params.theta", "params.phi"]
    assert space["params.theta"].low == 4.0


def test_grid_when_float_int_categorical_then_enumerated_values() -> None:
    assert tuning.parse_dimension("a=0:1").grid() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert tuning.parse_dimension("a=1:10000:log").grid() == pytest.approx([1, 10, 100, 1e3, 1e4])
    assert tuning.parse_dimension("a=3..5").grid() == [3, 4, 5]
    assert tuning.parse_dimension("a=true|[1,2]").grid() == ["true", "[1, 2]"]


def test_objective_value_when_hand_computed_then_rate_minus_scaled_median() -> None:
    # K = 4 seeds, L = 99 ticks: 0.5 − 100 / (4 · 100) = 0.25
    assert tuning.objective_value({"success_rate": 0.5, "ticks_median": 100}, 4, 99) == 0.25
    assert tuning.objective_value({"success_rate": 0.0, "ticks_median": None}, 4, 99) == 0.0


@given(
    st.integers(1, 60),
    st.integers(0, 1000),
    st.data(),
)
def test_objective_value_when_one_more_success_then_better_whatever_the_ticks(
    seeds: int, limit: int, data: st.DataObject
) -> None:
    wins = data.draw(st.integers(0, seeds - 1))
    slow = data.draw(st.floats(0, limit))
    fast = data.draw(st.floats(0, limit)) if wins else None
    better = {"success_rate": (wins + 1) / seeds, "ticks_median": slow}
    worse = {"success_rate": wins / seeds, "ticks_median": fast}
    assert tuning.objective_value(better, seeds, limit) > tuning.objective_value(
        worse, seeds, limit
    )


def test_best_set_when_applied_then_the_exact_values_come_back() -> None:
    values = {
        "params.theta": 12.345678901234567,
        "options.commitment": 1.0,
        "options.merge": False,
        "options.reset": "mean",
        "options.link_order": ["predecessor", "successor", "conflictor"],
        "params.max_iterations": 40,
    }
    document = apply_overrides({"params": {}, "options": {}}, tuning.best_set(values))
    assert document["params"] == {"theta": 12.345678901234567, "max_iterations": 40}
    assert document["options"] == {
        "commitment": 1.0,
        "merge": False,
        "reset": "mean",
        "link_order": ["predecessor", "successor", "conflictor"],
    }


def test_default_space_when_any_corner_applied_then_the_thesis_scenario_loads() -> None:
    space = tuning.default_space()
    assert {"params.phi", "params.gamma", "params.delta", "params.theta", "params.pi"} <= set(space)
    assert set(tuning.EXTENSION_KEYS) <= set(space)
    low = {k: d.choices[0] if d.kind == "categorical" else d.low for k, d in space.items()}
    high = {k: d.choices[-1] if d.kind == "categorical" else d.high for k, d in space.items()}
    for corner in (low, high):
        spec = load_scenario("dbn-cake-thesis", tuning.best_set(corner))
        assert spec.params.theta == corner["params.theta"]
        assert spec.options.as_dict()["reset"] == corner["options.reset"]


def _draws(sampler_name: str, seed: int) -> list[dict[str, Any]]:
    space = tuning.parse_space(["params.theta=1:40", "params.max_iterations=1..50", "o.m=a|b|c"])
    study = tuning.open_study("s", None, tuning.make_sampler(sampler_name, seed, space))
    study.optimize(lambda t: float(len(json.dumps(tuning.suggest(t, space)))), n_trials=6)
    return [tuning.decode(space, t.params) for t in study.trials]


@pytest.mark.parametrize("sampler", ["tpe", "random", "grid", "cmaes"])
def test_make_sampler_when_same_seed_then_same_trials_other_seed_other_trials(
    sampler: str,
) -> None:
    first = _draws(sampler, 7)
    assert first == _draws(sampler, 7)
    assert first != _draws(sampler, 8)
    assert all(1 <= d["params.max_iterations"] <= 50 and d["o.m"] in "abc" for d in first)


def test_make_sampler_when_unknown_then_error() -> None:
    with pytest.raises(ValueError, match="unknown sampler"):
        tuning.make_sampler("annealing", 0, {})


def _cli_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    assert main(list(args)) == 0
    document: dict[str, Any] = json.loads(capsys.readouterr().out)
    return document


def test_cli_tune_when_best_params_swept_with_set_then_same_numbers_and_plot_is_png(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    plot = tmp_path / "history.png"
    tuned = _cli_json(
        capsys,
        *("tune", "dbn-multigoal", "--trials", "3", "--seeds", "3", "--json"),
        *("--plot", str(plot)),
    )
    assert tuned["trials"] == 3 and tuned["storage"] is None
    assert set(tuned["best_params"]) == set(tuning.default_space())
    sets = [arg for item in tuned["best_set"] for arg in ("--set", item)]
    swept = _cli_json(capsys, "sweep", "dbn-multigoal", "--seeds", "3", "--json", *sets)
    assert swept["success_rate"] == tuned["best_success_rate"]
    assert swept["ticks_median"] == tuned["best_ticks_median"]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_tune_when_same_seed_then_same_study(capsys: pytest.CaptureFixture[str]) -> None:
    args = ("tune", "dbn-multigoal", "--trials", "2", "--seeds", "1", "--json", "--seed", "5")
    space = ("--space", "params.theta=5:20", "--space", "options.merge=true|false")
    first = _cli_json(capsys, *args, *space)
    assert set(first["best_params"]) == {"params.theta", "options.merge"}
    assert _cli_json(capsys, *args, *space) == first


def test_cli_tune_when_bad_space_or_key_then_usage_or_input_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["tune", "dbn-multigoal", "--trials", "1", "--space", "params.theta=9:1"]) == 2
    assert "low end" in capsys.readouterr().err
    assert main(["tune", "dbn-multigoal", "--trials", "1", "--space", "params.thetaa=1:2"]) == 1
    assert "thetaa" in capsys.readouterr().err
    assert main(["tune", "bake-cake", "--trials", "1"]) == 2
    assert "grid scenario" in capsys.readouterr().err


def test_cli_tune_when_two_processes_share_a_sqlite_storage_then_their_trials_add_up(
    tmp_path: Path,
) -> None:
    url = f"sqlite:///{tmp_path / 'study.db'}"
    common = [sys.executable, "-m", "app.cli", "tune", "dbn-multigoal", "--seeds", "1"]
    common += ["--trials", "2", "--storage", url, "--study", "shared", "--json"]
    common += ["--space", "params.theta=5:20"]
    procs = [
        subprocess.Popen(
            [*common, "--seed", str(seed)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in (1, 2)
    ]
    outputs = []
    try:
        for proc in procs:
            out, err = proc.communicate(timeout=240)
            assert proc.returncode == 0, err
            outputs.append(json.loads(out))
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert all(o["storage"] == url and o["study"] == "shared" for o in outputs)
    assert max(o["trials"] for o in outputs) == 4  # the later one saw the other's trials
    study = optuna.load_study(study_name="shared", storage=url)
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(done) == 4
    assert all("success_rate" in t.user_attrs for t in done)


def test_cli_tune_when_grid_sampler_and_process_pool_then_every_grid_point_tried(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    url = f"sqlite:///{tmp_path / 'grid.db'}"
    args = ["tune", "dbn-multigoal", "--trials", "2", "--seeds", "2", "--workers", "2"]
    args += ["--sampler", "grid", "--space", "params.max_iterations=50..51", "--json"]
    tuned = _cli_json(capsys, *args, "--storage", url)
    assert tuned["trials"] == 2 and tuned["best_params"]["params.max_iterations"] in (50, 51)
    study = optuna.load_study(study_name="tune-dbn-multigoal", storage=url)
    assert sorted(t.params["params.max_iterations"] for t in study.trials) == [50, 51]
