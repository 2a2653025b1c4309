"""`dbn serve`: start the web service (uvicorn) and print the URL of the GUI.

Options override the settings (``DBN_*`` environment variables, `app.settings`); an
option not given leaves the setting as configured. ``--db`` takes an SQLAlchemy URL or a
plain file path (an SQLite file). The socket is bound before the URL is printed, so the
printed port is the real one (also for ``--port 0``) and a port in use is reported as
an error.
"""

from __future__ import annotations

import argparse
import logging
import socket
import sys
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
        "--scenario", default=None, metavar="NAME|PATH", help="scenario (default dbn-cake)"
    )
    serve.add_argument("--seed", type=int, default=None, help="seed of a new run (default 0)")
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


def cmd_serve(args: argparse.Namespace) -> int:
    """Validate the scenario, bind the socket, print the GUI URL and serve until stopped."""
    import uvicorn

    from app.scenarios.loader import load_scenario
    from app.store.lock import StoreBusyError, writer_lock
    from app.web.app import create_app

    settings = settings_from_args(args)
    load_scenario(settings.scenario)  # fail early, with the loader's message
    try:
        writer = writer_lock(settings.database_url)  # one writer per store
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
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    print(f"dbn: GUI at {gui_url(settings.host, port)}  (API docs at /docs)", flush=True)
    config = uvicorn.Config(
        create_app(settings, writer=writer),
        log_level="info",
        timeout_graceful_shutdown=5,
        lifespan="on",
    )
    try:
        uvicorn.Server(config).run(sockets=[sock])
    except KeyboardInterrupt:
        # uvicorn shuts down gracefully on Ctrl+C, then re-raises the signal it captured
        pass
    finally:
        sock.close()
        writer.release()
    print("dbn: stopped", flush=True)
    return 0
