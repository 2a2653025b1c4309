"""A real PostgreSQL server for the tests, started and stopped by the test session.

`PostgresServer.start()` finds Debian's server binaries (``/usr/lib/postgresql/*/bin``
or ``initdb`` on the PATH), makes a cluster in a temporary folder with ``initdb`` (as the
``postgres`` user when the tests run as root: ``initdb`` refuses root), and starts it on
a free port of 127.0.0.1 with its socket in that folder; durability is off (fsync,
synchronous commit), since the cluster is thrown away. `stop()` stops it (fast
shutdown) and removes the folder. `database()` makes a fresh database from a template
migrated once (``CREATE DATABASE … TEMPLATE``), so a test starts on an empty, migrated
store in milliseconds.

`binaries()` returns None when no PostgreSQL server is installed: the fixtures then skip
with a message saying what to install (``./scripts/test`` installs it).
"""

from __future__ import annotations

import glob
import itertools
import os
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

PG_USER = "postgres"


def binaries() -> Path | None:
    """The folder of ``initdb``, ``pg_ctl`` and ``postgres``, or None if not installed."""
    for folder in sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True):
        if Path(folder, "initdb").is_file() and Path(folder, "pg_ctl").is_file():
            return Path(folder)
    found = shutil.which("initdb")
    if found and shutil.which("pg_ctl"):
        return Path(found).resolve().parent
    return None


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class PostgresServer:
    """One throw-away PostgreSQL cluster (see the module docstring)."""

    def __init__(self, bin_dir: Path) -> None:
        self.bin_dir = bin_dir
        self.folder = Path(tempfile.mkdtemp(prefix="dbn-pg-"))
        self.data = self.folder / "data"
        self.port = _free_port()
        self._as_postgres = os.geteuid() == 0
        self._names = itertools.count()
        self.template: str | None = None

    def _run(self, *args: str) -> None:
        command = [str(self.bin_dir / args[0]), *args[1:]]
        if self._as_postgres:
            command = ["runuser", "-u", PG_USER, "--", *command]
        subprocess.run(command, check=True, capture_output=True, timeout=120)

    def start(self) -> PostgresServer:
        if self._as_postgres:
            shutil.chown(self.folder, PG_USER)
        self._run("initdb", "-D", str(self.data), "-A", "trust", "-U", PG_USER, "--no-sync")
        options = (
            f"-h 127.0.0.1 -p {self.port} -k {self.folder} -c fsync=off "
            "-c synchronous_commit=off -c full_page_writes=off -c max_connections=200"
        )
        log = self.folder / "server.log"
        self._run("pg_ctl", "-D", str(self.data), "-l", str(log), "-o", options, "-w", "start")
        return self

    def stop(self) -> None:
        try:
            if self.data.exists():
                self._run("pg_ctl", "-D", str(self.data), "-m", "fast", "-w", "stop")
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)

    def url(self, database: str = "postgres") -> str:
        return f"postgresql+psycopg://{PG_USER}@127.0.0.1:{self.port}/{database}"

    def _admin(self, sql: str) -> None:
        import psycopg

        with psycopg.connect(
            host="127.0.0.1", port=self.port, user=PG_USER, dbname="postgres", autocommit=True
        ) as connection:
            connection.execute(sql)

    def migrated_template(self) -> str:
        """The name of a database migrated to head, made on first use."""
        if self.template is None:
            from app.store.db import make_engine
            from app.store.migrate import upgrade

            self._admin("CREATE DATABASE dbn_template")
            engine = make_engine(self.url("dbn_template"))
            try:
                upgrade(engine)
            finally:
                engine.dispose()
            self.template = "dbn_template"
        return self.template

    def database(self, *, migrated: bool = True) -> str:
        """The URL of a new database (a copy of the migrated template, or empty)."""
        name = f"dbn_test_{next(self._names)}"
        template = self.migrated_template() if migrated else "template0"
        self._admin(f"CREATE DATABASE {name} TEMPLATE {template}")
        return self.url(name)
