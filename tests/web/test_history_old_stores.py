"""The history window on an SQLite store written before orjson encoded the JSON columns
(SQLite only: PostgreSQL's JSONB cannot hold ``NaN``, so `test_postgres` does not import
this module)."""

from __future__ import annotations

from typing import Any

import pytest
from sqlalchemy import text

from app.store.db import make_engine
from tests.web.test_api import step

pytestmark = pytest.mark.anyio


async def test_history_window_when_a_stored_energy_is_nan_then_null_there(
    service: Any, database_url: str
) -> None:
    # Stores written before orjson encoded the JSON columns hold `NaN` (json.dumps wrote
    # it); orjson refuses it, the read falls back to json.loads, the answer has null.
    await step(service, 3)
    engine = make_engine(database_url)
    try:
        with engine.begin() as connection:
            connection.execute(
                text("UPDATE ticks SET energies = :text WHERE tick = 2"),
                {"text": '{"Explore": NaN, "Go to Kitchen": 0.25}'},
            )
    finally:
        engine.dispose()
    window = (
        await service.client.get(service.url("get_history_window"), params={"last": 3})
    ).json()
    assert window["ticks"] == [1, 2, 3]
    assert window["energies"]["Explore"][1] is None
    assert window["energies"]["Go to Kitchen"][1] == 0.25
