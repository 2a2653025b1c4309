"""kill -9 at seeded random moments of a real `dbn serve` on an SQLite file, with goal
commands sent in between: after every restart no tick, learned goal or behaviour, or
accepted command is lost, and the run goes on (bounded: 8 kills, under a minute)."""

from __future__ import annotations

import http.client
import random
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from .serve_process import DbnServe, get_json, send_json

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]

REPO = Path(__file__).resolve().parents[2]
KILLS = 8


def observe(url: str) -> dict[str, Any]:
    history = get_json(url + "api/history?limit=5000")
    return {
        "run_id": get_json(url + "api/runner")["run_id"],
        "ticks": [item["tick"] for item in history],
        "goals": {g["name"]: g for g in get_json(url + "api/goals")},
        "behaviours": {b["name"] for b in get_json(url + "api/behaviours")},
    }


def racing(url: str, value: float, outcome: dict[str, int]) -> None:
    """A PATCH that may be cut off by the kill."""
    try:
        outcome["status"] = send_json("PATCH", url, {"motivation": value})[0]
    except (OSError, http.client.HTTPException, ValueError):
        pass  # cut off: not acknowledged


def test_kill_9_when_repeated_at_random_moments_then_nothing_accepted_is_lost(
    tmp_path: Path,
) -> None:
    rng = random.Random(8)
    db = tmp_path / "dbn.db"
    accepted: dict[str, float] = {}  # goal -> the last motivation a 200 acknowledged
    in_flight: dict[str, float] = {}  # sent when the process was killed: may or may not be in
    before: dict[str, Any] | None = None
    continued = 0
    for _ in range(KILLS + 1):
        service = DbnServe(db, REPO, DBN_SNAPSHOT_EVERY="7", DBN_SCENARIO="dbn-cake")
        try:
            url = service.wait_ready()
            now = observe(url)
            if before is not None:
                assert now["run_id"] == before["run_id"]
                assert now["ticks"][: len(before["ticks"])] == before["ticks"]  # none lost
                assert now["ticks"] == list(range(1, len(now["ticks"]) + 1))  # no gap
                assert set(before["goals"]) <= set(now["goals"])
                assert before["behaviours"] <= now["behaviours"]
                for name, value in accepted.items():
                    allowed = {value, in_flight.get(name, value)}
                    assert now["goals"][name]["motivation"] in allowed, name
                    accepted[name] = now["goals"][name]["motivation"]
                deadline = time.monotonic() + 20
                while get_json(url + "healthz")["tick"] <= now["ticks"][-1]:
                    assert time.monotonic() < deadline, "the run did not go on"
                    time.sleep(0.05)
                continued += 1
                assert get_json(url + "healthz")["error_count"] == 0
            in_flight = {}
            for _ in range(rng.randint(2, 6)):  # commands at random moments
                time.sleep(rng.uniform(0.02, 0.3))
                goals = get_json(url + "api/goals")
                goal = rng.choice(goals)
                value = round(rng.uniform(0.1, 1.0), 2)
                status, body = send_json(
                    "PATCH", f"{url}api/goals/{goal['id']}", {"motivation": value}
                )
                assert status == 200, body
                accepted[goal["name"]] = value
            before = observe(url)
            # one more command racing the kill: acknowledged or not, it must not corrupt
            goal = rng.choice(list(before["goals"].values()))
            value = round(rng.uniform(0.1, 1.0), 2)
            outcome: dict[str, int] = {}
            target = f"{url}api/goals/{goal['id']}"
            thread = threading.Thread(target=racing, args=(target, value, outcome))
            thread.start()
            time.sleep(rng.uniform(0.0, 0.02))
            service.kill9()
            thread.join(timeout=15)
            if outcome.get("status") == 200:
                accepted[goal["name"]] = value
            else:
                in_flight[goal["name"]] = value
        finally:
            service.close()
    assert continued == KILLS
    with sqlite3.connect(db) as connection:
        assert connection.execute("pragma integrity_check").fetchone() == ("ok",)
