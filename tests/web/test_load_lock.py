"""`AgentLock`: mutual exclusion, and a release lets every queued command through at once."""

from __future__ import annotations

import asyncio

import pytest

from app.web.runner import AgentLock

pytestmark = pytest.mark.anyio


async def test_agent_lock_when_commands_queue_behind_a_tick_then_all_run_in_one_iteration() -> None:
    lock = AgentLock()
    order: list[str] = []
    release_tick = asyncio.Event()

    async def tick() -> None:
        async with lock:
            order.append("tick start")
            await release_tick.wait()
            order.append("tick end")

    async def command(name: str) -> None:
        async with lock:
            assert lock.locked()
            order.append(name)

    ticking = asyncio.create_task(tick())
    await asyncio.sleep(0)
    commands = [asyncio.create_task(command(f"c{i}")) for i in range(30)]
    await asyncio.sleep(0)
    assert order == ["tick start"] and lock.locked()
    release_tick.set()
    await ticking
    await asyncio.sleep(0)  # one iteration: every queued command has run
    assert order == ["tick start", "tick end", *(f"c{i}" for i in range(30))]
    assert all(task.done() for task in commands) and not lock.locked()


async def test_agent_lock_when_released_unlocked_then_error() -> None:
    with pytest.raises(RuntimeError):
        AgentLock().release()
