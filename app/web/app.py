"""The FastAPI application factory and the lifespan that owns the tick loop.

`create_app(settings)` builds the app: the JSON API and SSE stream (`app.web.routes`),
the GUI pages (`app.web.routes.pages`) and their static files at ``/static``. Its
lifespan, in order: takes the robot's writer lock in the store (`app.store.lock`: a
second service of the same robot on the same store refuses to start), opens the
database engine, runs the Alembic migrations (the only source of the schema), builds
the broadcaster and the runner, which continues the robot's run in the store or starts
a new one, and starts the runner's loop task; on shutdown it stops the loop (waiting
for a tick in progress, then writing the agent's snapshot), ends every SSE stream,
disposes the engine and releases the lock.
The lifespan's state is `ServiceState` on ``app.state.service``.

Requests pass, outermost first: `SecurityHeaders` (headers on every response),
`TrustedHosts` (Host names of `Settings.trusted_hosts`, 400 otherwise) and
`RequestGuard` (token, CSRF and body-size checks); see `app.web.security`. Every error
answer is an RFC 9457 problem (`app.web.errors`). On a
non-loopback bind the lifespan resolves the access token after the migrations (and
hands a newly generated one, once, to `on_new_token`, which prints its login URL).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException

from app import __version__
from app.settings import Settings, get_settings
from app.store.db import make_engine, make_sessionmaker
from app.store.lock import WriterLock, writer_lock
from app.store.migrate import upgrade
from app.web.broadcaster import Broadcaster
from app.web.deps import ServiceState
from app.web.errors import (
    ProblemError,
    http_error_handler,
    internal_error_handler,
    problem_error_handler,
    validation_error_handler,
)
from app.web.routes import docs, login, pages
from app.web.routes.api import api_router
from app.web.runner import AgentFactory, Runner
from app.web.security import (
    AccessGate,
    RequestGuard,
    SecurityHeaders,
    TrustedHosts,
    login_url,
    resolve_token,
)

logger = logging.getLogger(__name__)


def create_app(
    settings: Settings | None = None,
    *,
    agents: AgentFactory | None = None,
    on_new_token: Callable[[str], None] | None = None,
    writer: WriterLock | None = None,
) -> FastAPI:
    """The service's app; `settings` default to `get_settings()`, `agents` to the real
    agent; `on_new_token` is handed a newly generated access token, once (default: its
    login path goes to the log); `writer` is the store's writer lock when the caller took
    it already (`dbn serve` does, to refuse cleanly), else the lifespan takes it."""
    settings = settings or get_settings()
    gate = AccessGate(open=settings.open_access)

    def log_token(token: str) -> None:
        logger.warning("new access token; log in once at %s", login_url("/", token))

    tell = on_new_token or log_token

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        lock = writer if writer is not None else writer_lock(settings.database_url, settings.robot)
        engine = make_engine(settings.database_url)
        try:
            await asyncio.to_thread(upgrade, engine)
            sessions = make_sessionmaker(engine)
            if not gate.open:
                token_sha256, new = await asyncio.to_thread(resolve_token, settings, sessions)
                gate.configure(token_sha256)
                if new:
                    tell(new)
            broadcaster = Broadcaster(
                replay=settings.history.replay_events, queue_size=settings.history.client_queue
            )
            runner = Runner(
                settings=settings, sessions=sessions, broadcaster=broadcaster, agents=agents
            )
            await runner.start()
            app.state.service = ServiceState(
                settings=settings,
                engine=engine,
                sessions=sessions,
                broadcaster=broadcaster,
                runner=runner,
            )
            try:
                yield
            finally:
                await runner.stop()
                broadcaster.close()
                del app.state.service
        finally:
            engine.dispose()
            if writer is None:
                lock.release()
            logger.info("service stopped")

    app = FastAPI(
        title="dbn",
        summary="Dynamic behaviour network service (Peach 2019): a robot that learns goals "
        "and behaviours from wireless tags, steered from a web GUI.",
        version=__version__,
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
        swagger_ui_oauth2_redirect_url=None,
    )
    app.state.access = gate
    app.add_exception_handler(RequestValidationError, validation_error_handler)
    app.add_exception_handler(StarletteHTTPException, http_error_handler)
    app.add_exception_handler(ProblemError, problem_error_handler)
    app.add_exception_handler(Exception, internal_error_handler)
    app.add_middleware(RequestGuard, gate=gate, max_body_bytes=settings.max_body_bytes)
    app.add_middleware(TrustedHosts, hosts=settings.trusted_hosts())
    app.add_middleware(SecurityHeaders)
    app.include_router(api_router)
    app.include_router(pages.router)
    app.include_router(login.router)
    app.include_router(docs.router)
    app.mount("/static", StaticFiles(directory=pages.STATIC_DIR, check_dir=False), name="static")
    return app
