"""The service's settings, in one pydantic-settings class read through `get_settings()`.

Every field can be set from the environment with the prefix ``DBN_`` and nested groups
with ``__``, e.g. ``DBN_TICK_RATE=10`` or ``DBN_HISTORY__REPLAY_EVENTS=500``. The
defaults work with no configuration at all: an embedded SQLite file ``dbn.db`` in the
working directory, the service on 127.0.0.1:8000, the ``dbn-cake`` scenario, seed 0.

Tests build `Settings(...)` directly or clear the cache with
``get_settings.cache_clear()``.
"""

from __future__ import annotations

from functools import lru_cache

from pydantic import BaseModel, Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class HistorySettings(BaseModel):
    """How much of the past the service keeps and replays."""

    ticks_kept: int = Field(
        100_000, ge=0, description="tick-history rows kept per run (0: keep every tick)"
    )
    page_limit: int = Field(5_000, ge=1, description="largest `limit` of GET /api/history")
    replay_events: int = Field(
        2_000, ge=1, description="SSE events kept for clients reconnecting with Last-Event-ID"
    )
    client_queue: int = Field(
        256,
        ge=1,
        description="events queued per SSE client; a client that falls this far behind is dropped",
    )


class Settings(BaseSettings):
    """Configuration of `dbn serve` and of the web app built by `create_app`."""

    model_config = SettingsConfigDict(
        env_prefix="DBN_", env_nested_delimiter="__", extra="ignore", frozen=True
    )

    database_url: str = Field(
        "sqlite:///dbn.db", description="SQLAlchemy URL of the on-board store (§3.4)"
    )
    host: str = Field("127.0.0.1", description="address `dbn serve` listens on")
    port: int = Field(8000, ge=0, le=65_535, description="port `dbn serve` listens on")
    tick_rate: float = Field(
        4.0, gt=0, le=1_000, allow_inf_nan=False, description="ticks per second"
    )
    scenario: str = Field("dbn-cake", min_length=1, description="built-in name or JSON path")
    seed: int = Field(0, description="seed of the run started when there is none to continue")
    require_approval: bool | None = Field(
        None,
        description="new goals wait for a person's approval (§3.4, figure 3-6); "
        "unset: the scenario decides (by default they are accepted at once)",
    )
    start_running: bool = Field(True, description="tick from start-up (else start paused)")
    sse_ping: float = Field(15.0, gt=0, description="seconds between SSE keep-alive pings")
    sse_send_timeout: float | None = Field(
        None,
        gt=0,
        description="seconds a single SSE send may take before the client is dropped "
        "(unset: no deadline per send; a client that falls behind is dropped by its queue)",
    )
    snapshot_every: int = Field(
        50,
        ge=1,
        description="ticks between two snapshots of the agent in the store; the ticks and "
        "commands in between are replayed on restart",
    )
    history: HistorySettings = Field(default_factory=HistorySettings)


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings, read once from the environment."""
    return Settings()
