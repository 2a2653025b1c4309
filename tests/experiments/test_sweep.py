"""`dbn sweep`: per-seed run summaries, process pool identical to serial, flags."""

from __future__ import annotations

import io
import json
import logging

import pytest

from app.cli import main
from app.experiments.sweep import sweep
from app.scenarios.loader import load_scenario

PER_SEED_KEYS = {
    "seed",
    "success",
    "ticks",
    "completed_goals",
    "failed_goals",
    "stuck",
    "oscillation",
    "faults",
    "optimal_ticks",
    "ratio_to_optimal",
    "motivation_order",
    "classification",
}


def test_sweep_when_run_then_one_run_summary_per_seed_goals_in_completion_order() -> None:
    result = sweep(load_scenario("dbn-multigoal"), [3, 4])
    assert [r["seed"] for r in result["per_seed"]] == [3, 4]
    for run in result["per_seed"]:
        assert set(run) == PER_SEED_KEYS
        assert run["success"] and run["completed_goals"]
        assert run["faults"] == {"action_failure": 0, "detection_failure": 0, "tag_failure": 0}
        assert run["oscillation"]["detected"] is False
        assert isinstance(run["stuck"]["detected"], bool) and isinstance(run["failed_goals"], list)
        assert run["classification"] == "success"
        assert run["ratio_to_optimal"] == pytest.approx(run["ticks"] / run["optimal_ticks"])


def test_sweep_when_process_pool_then_identical_to_serial_seed_by_seed() -> None:
    spec = load_scenario("dbn-multigoal", ["faults.action_failure=0.1"])
    serial = sweep(spec, range(4))
    parallel = sweep(spec, range(4), workers=2)
    assert parallel == serial


def test_sweep_when_no_optimum_then_no_optimal_ticks_or_ratios() -> None:
    result = sweep(load_scenario("dbn-multigoal"), [0], optimum=False)
    assert result["per_seed"][0]["optimal_ticks"] is None
    assert result["ratio_to_optimal_median"] is None
    assert result["success_rate"] == 1.0


def test_sweep_when_progress_stream_given_then_bar_written() -> None:
    stream = io.StringIO()
    sweep(load_scenario("dbn-multigoal"), [0], progress=stream, optimum=False)
    assert "1/1" in stream.getvalue()


def test_cli_when_sweep_flags_then_quiet_workers_and_no_optimum_work(
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = ["sweep", "dbn-multigoal", "--seeds", "2", "--json", "--quiet", "--no-optimum"]
    assert main([*args, "--workers", "2"]) == 0
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert captured.err == ""
    assert [r["optimal_ticks"] for r in document["per_seed"]] == [None, None]
    assert main(["sweep", "dbn-multigoal", "--seeds", "1", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err


def test_cli_when_sweep_quiet_then_the_runs_warnings_are_silenced_too(
    caplog: pytest.LogCaptureFixture,
) -> None:
    args = ["sweep", "lab-broken-tag", "--seeds", "1", "--json", "--no-optimum"]
    assert main(args) == 0
    assert any("tag of sample rejected" in r.getMessage() for r in caplog.records)
    caplog.clear()
    assert main([*args, "--quiet"]) == 0
    assert not [r for r in caplog.records if r.levelno < logging.ERROR]
    assert logging.getLogger("app").level == logging.NOTSET  # restored afterwards
