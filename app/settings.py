"""The service's settings, in one pydantic-settings class read through `get_settings()`.

Every field can be set from the environment with the prefix ``DBN_`` and nested groups
with ``__``, e.g. ``DBN_TICK_RATE=10`` or ``DBN_HISTORY__REPLAY_EVENTS=500``. The
defaults work with no configuration at all: an embedded SQLite file ``dbn.db`` in the
working directory, the service on 127.0.0.1:8000, the ``dbn-cake`` scenario, seed 0.

Tests build `Settings(...)` directly or clear the cache with
``get_settings.cache_clear()``.
"""

from __future__ import annotations

import ipaddress
from functools import lru_cache
from typing import Annotated, Final

from pydantic import BaseModel, Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

MIN_TICK_RATE: Final = 0.1
"""Slowest tick rate (ticks per second) a setting or `PATCH /api/runner` may ask for."""
MAX_TICK_RATE: Final = 1_000.0
"""Fastest tick rate."""
SQLITE_INT_MIN: Final = -(2**63)
"""Smallest integer the store can hold (SQLite's INTEGER and PostgreSQL's BIGINT are signed
64-bit; `app.store.models.BigInt` is the column type)."""
SQLITE_INT_MAX: Final = 2**63 - 1
"""Largest integer the store can hold."""
ROBOT_PATTERN: Final = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"
"""A robot's name: 1 to 64 letters, digits, ``_ . -``, not starting with a sign."""


def is_loopback(host: str) -> bool:
    """Whether `host` binds only this machine: 127.0.0.0/8, ::1 or ``localhost``."""
    name = host.strip().strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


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
    store_records: bool = Field(
        False,
        description="store every tick's decision record as it is made; by default a record "
        "is recomputed, identically, by replay when GET /api/ticks/{tick} first asks for it",
    )


class Settings(BaseSettings):
    """Configuration of `dbn serve` and of the web app built by `create_app`."""

    model_config = SettingsConfigDict(
        env_prefix="DBN_", env_nested_delimiter="__", extra="ignore", frozen=True
    )

    database_url: str = Field(
        "sqlite:///dbn.db",
        description="SQLAlchemy URL of the on-board store (§3.4): an SQLite file, or "
        "PostgreSQL (postgresql+psycopg://user@host/db, the postgres extra) shared by robots",
    )
    robot: str = Field(
        "default",
        pattern=ROBOT_PATTERN,
        description="the robot this service drives: it continues that robot's newest run in "
        "the store; one service per robot and store (`--robot`, `DBN_ROBOT`)",
    )
    host: str = Field("127.0.0.1", description="address `dbn serve` listens on")
    port: int = Field(8000, ge=0, le=65_535, description="port `dbn serve` listens on")
    tick_rate: float = Field(
        4.0,
        ge=MIN_TICK_RATE,
        le=MAX_TICK_RATE,
        allow_inf_nan=False,
        description=f"ticks per second, {MIN_TICK_RATE} to {MAX_TICK_RATE:g}",
    )
    scenario: str = Field("dbn-cake", min_length=1, description="built-in name or JSON path")
    seed: int = Field(
        0,
        ge=SQLITE_INT_MIN,
        le=SQLITE_INT_MAX,
        description="seed of the run started when there is none to continue",
    )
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
    token: SecretStr | None = Field(
        None,
        min_length=16,
        description="access token required on a non-loopback bind (`DBN_TOKEN`); unset: "
        "one is generated at first start, kept (hashed) in the store and printed once",
    )
    require_token: bool = Field(
        False,
        description="require the token on a loopback bind too (`DBN_REQUIRE_TOKEN`), e.g. "
        "on a machine shared with other users, who can reach loopback",
    )
    allowed_hosts: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Host header values served, comma-separated (`DBN_ALLOWED_HOSTS`); "
        "empty: localhost, 127.0.0.1, ::1 and the bind host; '*' serves any",
    )
    max_body_bytes: int = Field(
        65_536, ge=1_024, le=16_777_216, description="largest request body (413 beyond)"
    )

    @field_validator("allowed_hosts", mode="before")
    @classmethod
    def _split_hosts(cls, value: object) -> object:
        if isinstance(value, str):
            return [part.strip() for part in value.split(",") if part.strip()]
        return value

    @property
    def open_access(self) -> bool:
        """No token needed: the service listens on a loopback address only (and
        `require_token` is off)."""
        return is_loopback(self.host) and not self.require_token

    def trusted_hosts(self) -> list[str]:
        """The Host header names served (IPv6 literals in brackets, as in a Host header)."""
        names = self.allowed_hosts or ["localhost", "127.0.0.1", "::1", self.host]
        hosts: list[str] = []
        for name in names:
            host = name.strip().lower()
            if ":" in host and not host.startswith("["):
                host = f"[{host}]"
            if host in ("0.0.0.0", "[::]"):
                continue  # a wildcard bind is no name a browser sends
            if host not in hosts:
                hosts.append(host)
        return hosts


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings, read once from the environment."""
    return Settings()
