"""Where the persisted tick's time goes: the runner's loop of `bench_service` section 1,
with CPU timers around its parts.

Run from the project root (about 20 s, no network):

    .venv/bin/python -m benchmarks.bench_tick_split [--ticks 300] [--repeats 5]

Each repeat runs the bare agent tick and then the runner's loop flat out on a fresh
SQLite file (`bench_service.bare_ticks`, `bench_service.persisted_ticks`, warmed up and
the heap frozen as ``dbn serve`` does), with the process's CPU time (`time.process_time`)
summed over every call of the functions below; each line is the median over the repeats
of that sum divided by the ticks. Parts nest (``advance`` holds ``agent tick``, ``write``
holds ``record_tick`` and ``insert ticks``), and what runs inside a part, garbage
collection included, counts for it. The service's agent makes no decision record (they
are recomputed on request, `app.web.past.replayed_record`), so none is timed here. The
timers cost a little themselves, so the persisted total here is slightly above
`bench_service`'s.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks.bench_service import bare_ticks, persisted_ticks


def _timed(owner: Any, name: str, label: str, totals: dict[str, float]) -> Callable[[], None]:
    """Wrap ``owner.name`` so its CPU time adds to ``totals[label]``; returns the undo."""
    original = getattr(owner, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        started = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            totals[label] += time.process_time() - started

    setattr(owner, name, timed)
    return lambda: setattr(owner, name, original)


def parts() -> list[tuple[Any, str, str]]:
    """(owner, attribute, label) of every timed part."""
    from app.agent.agent import Agent
    from app.store import repository
    from app.web import recorder, runner
    from app.web.publisher import Publisher

    return [
        (runner.Runner, "_advance", "advance (lock held)"),
        (Agent, "tick", "  agent tick"),
        (runner, "plain_json", "  plain_json(result)"),
        (Agent, "snapshot", "  agent snapshot (every 50)"),
        (recorder.Recorder, "_commit", "write (group commit)"),
        (recorder.Recorder, "record_tick", "  record_tick"),
        (repository, "save_snapshot", "    save snapshot (every 50)"),
        (repository, "prune_ticks", "    prune history (every 50)"),
        (repository, "sync_goals", "    goals changed"),
        (repository, "write_behaviours", "    behaviours learned"),
        (repository, "add_tags", "    tags read"),
        (repository, "add_ticks", "  insert ticks (executemany)"),
        (runner.Runner, "_finish", "publish (tick written)"),
        (Publisher, "tick_written", "  tick event"),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    from app.web.serve import freeze_heap

    results: dict[str, list[float]] = defaultdict(list)
    with tempfile.TemporaryDirectory(prefix="dbn-split-") as tmp:
        folder = Path(tmp)
        bare_ticks(10)
        asyncio.run(persisted_ticks(10, folder, -1))
        freeze_heap()
        for index in range(args.repeats):
            results["bare agent tick"].append(bare_ticks(args.ticks)[1])
            totals: dict[str, float] = defaultdict(float)
            undo = [_timed(owner, name, label, totals) for owner, name, label in parts()]
            try:
                _wall, cpu = asyncio.run(persisted_ticks(args.ticks, folder, index))
            finally:
                for restore in reversed(undo):
                    restore()
            results["persisted tick"].append(cpu)
            for label, total in totals.items():
                results[label].append(total / args.ticks)
    print(f"CPU ms per tick, dbn-cake seed 0, ticks 1-{args.ticks}, median of {args.repeats}:")
    order = ["bare agent tick", "persisted tick", *(label for _o, _n, label in parts())]
    for label in order:
        if results.get(label):
            print(f"  {label:34} {statistics.median(results[label]) * 1e3:6.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
