"""Where a sweep's runs execute: one `concurrent.futures.Executor` chosen by `open_executor`.

The sweep submits one job per seed and collects the results in seed order, whatever runs
them, so serial, process-pool and Dask sweeps share one code path and give identical
results seed by seed (every run is reproducible from scenario, seed and parameters).

Names (`dbn sweep --executor`, `dbn tune --executor`):

- none or ``serial``: in this process, one run after another (`--workers 1`);
- ``processes[:N]``: a local process pool of N (default `--workers`) processes;
- ``dask://HOST:PORT``: the workers of a running Dask cluster (``dask scheduler`` and
  ``dask worker tcp://HOST:PORT``), through `distributed.Client(...).get_executor()`
  (extra ``dask``); the workers must be able to import this package;
- ``dask+local[:N]``: a Dask cluster of N single-threaded worker processes started here
  for the sweep and stopped after it (default N: `--workers` when above 1, else the CPUs).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any, ParamSpec, TypeVar

P = ParamSpec("P")
T = TypeVar("T")


class SerialExecutor(Executor):
    """Runs each job at `submit`, in the caller's process; the future is already done."""

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        future: Future[T] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:
            future.set_exception(error)
        return future


def _count(text: str, name: str) -> int:
    try:
        count = int(text)
    except ValueError:
        raise ValueError(f"executor {name!r}: {text!r} is not a number of workers") from None
    if count < 1:
        raise ValueError(f"executor {name!r}: the number of workers must be at least 1")
    return count


@contextmanager
def open_executor(name: str | None = None, workers: int = 1) -> Iterator[Executor]:
    """The executor `name` describes (module docstring), shut down when the block ends."""
    if workers < 1:
        raise ValueError("workers must be at least 1")
    kind, _, count = (name or "").partition(":")
    if kind in ("", "serial") and not count:
        if workers == 1:
            yield SerialExecutor()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                yield pool
    elif kind == "processes":
        with ProcessPoolExecutor(
            max_workers=_count(count, name or "") if count else workers
        ) as pool:
            yield pool
    elif kind == "dask":
        address = (name or "").removeprefix("dask://")
        if not (name or "").startswith("dask://") or not address:
            raise ValueError(f"executor {name!r}: expected dask://HOST:PORT")
        if workers != 1:
            raise ValueError("--workers is for the process pool; a Dask cluster has its own")
        with _dask_client(f"tcp://{address}") as client:
            yield client.get_executor(pure=False)
    elif kind == "dask+local":
        n = (
            _count(count, name or "")
            if count
            else (workers if workers > 1 else os.cpu_count() or 1)
        )
        with _dask_client(None, n) as client:
            yield client.get_executor(pure=False)
    else:
        raise ValueError(
            f"unknown executor {name!r}; expected serial, processes[:N], dask://HOST:PORT "
            "or dask+local[:N]"
        )


@contextmanager
def _dask_client(address: str | None, local_workers: int = 1) -> Iterator[Any]:
    """A `distributed.Client` of the cluster at `address`, or of a new local one."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("Dask executors need the dask extra: pip install -e '.[dask]'") from None
    if address is not None:
        with Client(address, timeout=30) as client:  # type: ignore[no-untyped-call]
            yield client
        return
    with (
        LocalCluster(  # type: ignore[no-untyped-call]
            n_workers=local_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,  # type: ignore[no-untyped-call]
    ):
        yield client
