"""`open_executor`: one executor per name; the serial one runs at submit."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import pytest

from app.experiments.executors import SerialExecutor, open_executor


def _halve(n: int) -> float:
    if n < 0:
        raise ValueError("negative")
    return n / 2


def test_open_executor_when_serial_or_processes_then_that_executor_with_results() -> None:
    with open_executor() as serial:
        assert isinstance(serial, SerialExecutor)
        assert serial.submit(_halve, 3).result() == 1.5
    with open_executor("serial") as serial:
        assert isinstance(serial, SerialExecutor)
    with open_executor(None, workers=2) as pool:
        assert isinstance(pool, ProcessPoolExecutor)
        assert [f.result() for f in [pool.submit(_halve, n) for n in range(3)]] == [0, 0.5, 1]
    with open_executor("processes:2") as pool:
        assert isinstance(pool, ProcessPoolExecutor)


def test_serial_executor_when_job_raises_then_future_holds_the_error() -> None:
    future = SerialExecutor().submit(_halve, -1)
    with pytest.raises(ValueError, match="negative"):
        future.result()


@pytest.mark.parametrize(
    ("name", "workers", "message"),
    [
        ("threads", 1, "unknown executor"),
        ("processes:0", 1, "at least 1"),
        ("processes:x", 1, "not a number"),
        ("dask+local:two", 1, "not a number"),
        ("dask:", 1, "dask://HOST:PORT"),
        ("dask://127.0.0.1:1", 2, "--workers"),
        (None, 0, "at least 1"),
    ],
)
def test_open_executor_when_bad_name_then_clear_error(
    name: str | None, workers: int, message: str
) -> None:
    with pytest.raises(ValueError, match=message), open_executor(name, workers):
        pass


def test_cli_sweep_when_unknown_executor_then_usage_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from app.cli import main

    assert main(["sweep", "dbn-multigoal", "--seeds", "1", "--executor", "threads"]) == 2
    assert "unknown executor" in capsys.readouterr().err


def test_test_extra_when_installed_then_brings_dask_and_optuna_for_ci() -> None:
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    assert any(d.startswith("distributed") for d in extras["dask"])
    assert any(d.startswith("optuna") for d in extras["tune"])
    assert any("dask" in d and "tune" in d for d in extras["test"] if d.startswith("dbn["))
