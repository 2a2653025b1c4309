"""Ticks share commits when the loop runs ahead of the store (`Recorder`, GROUP_TICKS),
and every tick still arrives, in order, with its decision record."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest
from sqlalchemy import select

from app.settings import Settings
from app.store.db import make_engine, make_sessionmaker
from app.store.models import TickRow
from app.web.broadcaster import Broadcaster
from app.web.runner import MAX_TICK_RATE, Runner

pytestmark = pytest.mark.anyio

TICKS = 60


async def test_runner_when_loop_runs_flat_out_then_ticks_share_commits_and_all_are_stored(
    database_url: str,
) -> None:
    engine = make_engine(database_url)
    sessions = make_sessionmaker(engine)
    settings = Settings(
        database_url=database_url, scenario="dbn-cake", seed=0, tick_rate=MAX_TICK_RATE
    )
    runner = Runner(settings=settings, sessions=sessions, broadcaster=Broadcaster())
    published: list[int] = []
    done = asyncio.Event()

    def written(outcome: Any) -> None:
        published.append(outcome.record.tick)
        if outcome.record.tick >= TICKS:
            runner.running = False
            done.set()

    runner.hooks.append(written)
    await runner.start()
    try:
        await asyncio.wait_for(done.wait(), 120)
    finally:
        await runner.stop()
    try:
        with sessions() as session:
            rows = list(session.scalars(select(TickRow).order_by(TickRow.tick)))
    finally:
        engine.dispose()
    assert published[:TICKS] == list(range(1, TICKS + 1))
    assert [r.tick for r in rows][:TICKS] == list(range(1, TICKS + 1))
    assert all(r.record is None for r in rows)  # recomputed on request (app.web.past)
    assert runner.recorder.commits < TICKS  # grouped: fewer commits than ticks
