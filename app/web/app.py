"""The FastAPI application factory and the lifespan that owns the tick loop.

`create_app(settings)` builds the app: the JSON API and SSE stream (`app.web.routes`),
the GUI pages (`app.web.routes.pages`) and their static files at ``/static``. Its
lifespan, in order: opens the database engine, runs the Alembic migrations (the only
source of the schema), builds the broadcaster and the runner, which continues the run
in the store or starts a new one, and starts the runner's loop task; on shutdown it
stops the loop (waiting for a tick in progress), ends every SSE stream and disposes the
engine. The lifespan's state is `ServiceState` on ``app.state.service``.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.staticfiles import StaticFiles

from app import __version__
from app.settings import Settings, get_settings
from app.store.db import make_engine, make_sessionmaker
from app.store.migrate import upgrade
from app.web.broadcaster import Broadcaster
from app.web.deps import ServiceState
from app.web.errors import validation_error_handler
from app.web.routes import pages
from app.web.routes.api import api_router
from app.web.runner import AgentFactory, Runner

logger = logging.getLogger(__name__)


def create_app(settings: Settings | None = None, *, agents: AgentFactory | None = None) -> FastAPI:
    """The service's app; `settings` default to `get_settings()`, `agents` to the real agent."""
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        engine = make_engine(settings.database_url)
        try:
            await asyncio.to_thread(upgrade, engine)
            sessions = make_sessionmaker(engine)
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
            logger.info("service stopped")

    app = FastAPI(
        title="dbn",
        summary="Dynamic behaviour network service (Peach 2019): a robot that learns goals "
        "and behaviours from wireless tags, steered from a web GUI.",
        version=__version__,
        lifespan=lifespan,
    )
    app.add_exception_handler(RequestValidationError, validation_error_handler)
    app.include_router(api_router)
    app.include_router(pages.router)
    app.mount("/static", StaticFiles(directory=pages.STATIC_DIR, check_dir=False), name="static")
    return app
