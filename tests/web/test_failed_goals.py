"""A goal that fails, end to end: the real agent, a live server, SSE and the REST API."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import anyio
import httpx
import pytest

from tests.web.failing_world import FAILING_WORLD

pytestmark = pytest.mark.anyio


async def test_failed_goal_when_action_keeps_failing_then_goal_event_failed_reason_and_retry(
    start_live_server: Any, make_settings: Any, sse_reader: Any, tmp_path: Path
) -> None:
    scenario = tmp_path / "failing-world.json"
    scenario.write_text(json.dumps(FAILING_WORLD))
    settings = make_settings(scenario=str(scenario))
    with anyio.fail_after(20):
        async with (
            start_live_server(settings, real=True) as live,
            httpx.AsyncClient() as client,
            client.stream("GET", live.url("events")) as response,
        ):
            events = sse_reader(response)
            await events.until(lambda f: f.event == "clients")
            for _ in range(3):
                assert (await client.post(live.url("step"), json={})).status_code == 200
            frame = await events.until(lambda f: f.event == "goal" and f.data["change"] == "failed")
            goal = frame.data["goal"]
            assert (goal["name"], goal["status"]) == ("Charge Battery", "failed")
            assert goal["reason"] == "Fetch Cable failed 3 times in a row: no object called 'Cable'"
            listed = (await client.get(live.url("list_goals"))).json()
            stored = next(g for g in listed if g["name"] == "Charge Battery")
            assert (stored["status"], stored["reason"], stored["version"]) == (
                "failed",
                goal["reason"],
                goal["version"],
            )
            explore = next(g for g in listed if g["name"] == "Explore")
            assert explore["reason"] is None
            # restarting a failed goal is the retry; cancelling it is not allowed
            cancel = await client.post(live.url("cancel_goal", goal_id=goal["id"]), json={})
            assert cancel.status_code == 409
            retry = await client.post(live.url("restart_goal", goal_id=goal["id"]), json={})
            assert retry.status_code == 200
            assert (retry.json()["status"], retry.json()["reason"]) == ("active", None)
            again = await events.until(
                lambda f: f.event == "goal" and f.data["change"] == "restarted"
            )
            assert again.data["goal"]["status"] == "active"
