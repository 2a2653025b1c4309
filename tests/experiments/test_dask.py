"""Sweeps on Dask: a real `dask scheduler` and `dask worker` (subprocesses on 127.0.0.1) and a
`dask+local:2` cluster give the serial sweep's results, seed by seed."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.cli import main
from app.experiments.executors import open_executor
from app.experiments.sweep import sweep
from app.scenarios.loader import load_scenario

pytestmark = pytest.mark.slow  # a cluster takes 10 to 20 s to start on this machine
DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[str]:
    """`dask scheduler` and one single-threaded `dask worker`; both stop on their own after a
    bounded idle time and are always killed at the end."""
    port = _free_port()
    address = f"127.0.0.1:{port}"
    log = (tmp_path / "dask.log").open("w")
    common = ["--no-dashboard", "--host", "127.0.0.1"]
    procs = [
        subprocess.Popen(
            [str(DASK), "scheduler", "--port", str(port), "--idle-timeout", "300s", *common],
            stdout=log,
            stderr=subprocess.STDOUT,
        )
    ]
    try:
        procs.append(
            subprocess.Popen(
                [str(DASK), "worker", f"tcp://{address}", "--nthreads", "1", "--nworkers", "1"]
                + ["--death-timeout", "60", *common],
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        )
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        log.close()


def test_sweep_when_dask_cluster_then_identical_to_serial_seed_by_seed(
    dask_cluster: str, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = load_scenario("dbn-multigoal", ["faults.action_failure=0.1"])
    serial = sweep(spec, range(4))
    with open_executor(f"dask://{dask_cluster}") as executor:
        assert sweep(spec, range(4), executor=executor) == serial
    args = ["sweep", "dbn-multigoal", "--set", "faults.action_failure=0.1", "--seeds", "4"]
    assert main([*args, "--json", "--quiet", "--executor", f"dask://{dask_cluster}"]) == 0
    assert json.loads(capsys.readouterr().out)["per_seed"] == serial["per_seed"]


def test_sweep_when_dask_local_cluster_then_identical_to_serial() -> None:
    spec = load_scenario("dbn-multigoal")
    with open_executor("dask+local:2") as executor:
        parallel = sweep(spec, range(4), optimum=False, executor=executor)
    assert parallel == sweep(spec, range(4), optimum=False)
