"""`dbn serve`: start the web service (uvicorn) and print the URL of the GUI.

Options override the settings (``DBN_*`` environment variables, `app.settings`); an
option not given leaves the setting as configured. ``--db`` takes an SQLAlchemy URL or a
plain file path (an SQLite file). The socket is bound before the URL is printed, so the
printed port is the real one (also for ``--port 0``) and a port in use is reported as
an error.

The start-up line says which access mode is on (`app.web.security`): open on a loopback
bind, a token otherwise; a bind on every interface (``0.0.0.0``/``::``) is warned about.
``--new-token`` replaces the stored token (the old login URL stops working) and prints
the new login URL. SIGTERM and Ctrl+C stop the service gracefully (the tick in progress
finishes, streams end, the store is closed); it prints ``dbn: stopped`` and exits 0.
"""

from __future__ import annotations

import argparse
import gc
import logging
import signal
import socket
import sys
from types import FrameType
from typing import Any


def add_serve_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the `serve` subcommand to the `dbn` parser's subparsers."""
    serve: argparse.ArgumentParser = sub.add_parser(
        "serve", help="run the web service: live GUI, REST API and event stream"
    )
    serve.add_argument("--host", default=None, help="address to listen on (default 127.0.0.1)")
    serve.add_argument("--port", type=int, default=None, help="port (default 8000; 0: any free)")
    serve.add_argument(
        "--db", default=None, metavar="URL", help="database URL or SQLite file (default dbn.db)"
    )
    serve.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help="the robot this service drives; several robots share one store (default: default)",
    )
    serve.add_argument(
        "--scenario", default=None, metavar="NAME|PATH", help="scenario (default dbn-cake)"
    )
    serve.add_argument("--seed", type=int, default=None, help="seed of a new run (default 0)")
    serve.add_argument(
        "--new-token",
        action="store_true",
        help="replace the stored access token and print the new login URL (non-loopback bind)",
    )
    serve.set_defaults(func=cmd_serve)
    return serve


def database_url(value: str) -> str:
    """An SQLAlchemy URL as given, or an SQLite URL for a plain file path."""
    return value if "://" in value else f"sqlite:///{value}"


def settings_from_args(args: argparse.Namespace) -> Any:
    """Settings from the environment with the options given on the command line on top."""
    from app.settings import Settings

    overrides: dict[str, Any] = {}
    if args.host is not None:
        overrides["host"] = args.host
    if args.port is not None:
        overrides["port"] = args.port
    if args.db is not None:
        overrides["database_url"] = database_url(args.db)
    if args.robot is not None:
        overrides["robot"] = args.robot
    if args.scenario is not None:
        overrides["scenario"] = args.scenario
    if args.seed is not None:
        overrides["seed"] = args.seed
    return Settings(**overrides)


def gui_url(host: str, port: int) -> str:
    """The address a browser on this machine opens."""
    shown = {"0.0.0.0": "127.0.0.1", "::": "[::1]"}.get(host, host)
    if ":" in shown and not shown.startswith("["):
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/"


def _startup_lines(settings: Any, url: str) -> list[str]:
    from app.web.security import access_mode

    lines = [f"dbn: GUI at {url}  (API docs at /docs; {access_mode(settings)})"]
    if settings.host in ("0.0.0.0", "::"):
        lines.append(
            f"dbn: warning: listening on every interface ({settings.host}): other machines "
            "can reach the service; they need the token, and the Host names they use must "
            "be listed in DBN_ALLOWED_HOSTS"
        )
    return lines


def _replace_token(settings: Any, url: str) -> None:
    from app.store.db import make_engine, make_sessionmaker
    from app.store.migrate import upgrade
    from app.web.security import login_url, replace_token

    engine = make_engine(settings.database_url)
    try:
        upgrade(engine)
        token = replace_token(make_sessionmaker(engine))
    finally:
        engine.dispose()
    print(
        f"dbn: new access token (the old one no longer works); log in once at "
        f"{login_url(url, token)}",
        flush=True,
    )


class _Terminated:
    """SIGTERM handler in force after uvicorn's own: uvicorn shuts down on SIGTERM, then
    raises the signal again; this handler takes it, so the process exits normally."""

    def __init__(self) -> None:
        self.received = False

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.received = True


def freeze_heap() -> None:
    """Take every object alive now out of the cyclic garbage collector's passes.

    What start-up made (modules, the app, the settings: about 120 000 objects) lives as
    long as the process; without `gc.freeze` every full collection walks it again, about
    100 ms on this machine, a stall of two ticks at 20 ticks/s and, averaged over a run,
    0.1 to 0.3 ms a tick (`benchmarks/bench_service.py`). The garbage of start-up is
    collected first, so none is kept for ever."""
    gc.collect()
    gc.freeze()


def cmd_serve(args: argparse.Namespace) -> int:
    """Validate the scenario, bind the socket, print the GUI URL and serve until stopped."""
    import uvicorn

    from app.scenarios.loader import load_scenario
    from app.store.lock import StoreBusyError, writer_lock
    from app.web.app import create_app

    settings = settings_from_args(args)
    load_scenario(settings.scenario)  # fail early, with the loader's message
    try:
        writer = writer_lock(settings.database_url, settings.robot)  # one writer per robot
    except StoreBusyError as error:
        print(f"dbn: error: {error}", file=sys.stderr)
        return 3
    family = socket.AF_INET6 if ":" in settings.host else socket.AF_INET
    try:
        sock = socket.create_server((settings.host, settings.port), family=family)
    except OSError as error:
        print(
            f"dbn: error: cannot listen on {settings.host}:{settings.port}: {error}",
            file=sys.stderr,
        )
        writer.release()
        return 2
    port = sock.getsockname()[1]
    settings = settings.model_copy(update={"port": port})
    url = gui_url(settings.host, port)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    for line in _startup_lines(settings, url):
        print(line, flush=True)
    if getattr(args, "new_token", False) and not settings.open_access:
        _replace_token(settings, url)

    def print_login(token: str) -> None:
        from app.web.security import login_url

        print(f"dbn: new access token; log in once at {login_url(url, token)}", flush=True)

    config = uvicorn.Config(
        create_app(settings, on_new_token=print_login, writer=writer),
        log_level="info",
        timeout_graceful_shutdown=5,
        lifespan="on",
    )
    freeze_heap()
    terminated = _Terminated()
    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        uvicorn.Server(config).run(sockets=[sock])
    except KeyboardInterrupt:
        # uvicorn shuts down gracefully on Ctrl+C, then re-raises the signal it captured
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        sock.close()
        writer.release()
    how = " (SIGTERM)" if terminated.received else ""
    print(f"dbn: stopped{how}", flush=True)
    return 0
