"""The real service in process (the real agent, a real SQLite file, the app's lifespan)
for HTTP tests: `real_service(settings)` yields a client, `settings_maker` the settings
factory a module's `real_settings` fixture returns, `steps` steps the paused runner."""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

import httpx

from app.settings import Settings
from app.web.app import create_app


@asynccontextmanager
async def real_service(settings: Settings) -> AsyncIterator[httpx.AsyncClient]:
    app = create_app(settings)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1") as client:
            yield client


def settings_maker(database_url: str, **defaults: Any) -> Callable[..., Settings]:
    """Settings of dbn-cake, seed 0, paused, on `database_url`, with a module's `defaults`
    and then a test's overrides."""

    def make(**overrides: Any) -> Settings:
        values: dict[str, Any] = {
            "database_url": database_url,
            "scenario": "dbn-cake",
            "seed": 0,
            "start_running": False,
            **defaults,
        }
        return Settings(**{**values, **overrides})

    return make


async def steps(client: httpx.AsyncClient, count: int) -> None:
    for _ in range(count):
        assert (await client.post("/api/runner/step", json={})).status_code == 200
