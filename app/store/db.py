"""Engine and session factories for the store (SQLite or PostgreSQL).

SQLite (the embedded default) gets, on every new connection, write-ahead logging so the
web handlers read while the tick loop writes, a busy timeout instead of immediate
"database is locked" errors, and foreign keys. An in-memory URL shares one connection
(`StaticPool`) so every session sees the same database. Other backends (PostgreSQL,
``postgresql+psycopg://``) get none of that, only a pool that checks a connection before
handing it out.
"""

from __future__ import annotations

import json
from typing import Any

import orjson
from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker
from sqlalchemy.pool import StaticPool

BUSY_TIMEOUT_MS = 5_000


def json_text(value: Any) -> str:
    """A JSON column's text: orjson (several times faster than `json.dumps`, and the
    service writes several documents every tick), `json.dumps` for what orjson refuses
    (integers beyond 64 bits, keys that are not strings). JSON has no NaN or infinity:
    orjson writes null for them (as PostgreSQL needs), where `json.dumps` wrote ``NaN``."""
    try:
        return orjson.dumps(value).decode()
    except TypeError:
        return json.dumps(value)


def make_engine(url: str) -> Engine:
    """An engine for `url`; SQLite connections get WAL, busy_timeout and foreign keys."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite":
        # a server may restart under a long-running service: test pooled connections first
        return create_engine(url, pool_pre_ping=True, json_serializer=json_text)
    memory = parsed.database in (None, "", ":memory:")
    kwargs: dict[str, Any] = {
        "connect_args": {"check_same_thread": False},
        "json_serializer": json_text,
    }
    if memory:
        kwargs["poolclass"] = StaticPool
    engine = create_engine(url, **kwargs)

    @event.listens_for(engine, "connect")
    def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
        cursor = dbapi_connection.cursor()
        try:
            if not memory:
                cursor.execute("PRAGMA journal_mode=WAL")
            cursor.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")
            cursor.execute("PRAGMA foreign_keys=ON")
            cursor.execute("PRAGMA synchronous=NORMAL")
        finally:
            cursor.close()

    return engine


def make_sessionmaker(engine: Engine) -> sessionmaker[Session]:
    """Sessions bound to `engine` that keep loaded objects usable after commit."""
    return sessionmaker(engine, expire_on_commit=False)
