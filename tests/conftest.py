"""Settings and fixtures for the whole suite.

Hypothesis: no per-example deadline and no "too slow" health check. The machines are
shared and noisy (DEVELOPERS.md), so a timing limit inside a property test fails on load,
not on a wrong property; speed lives in benchmarks/.

`postgres_server`: one real PostgreSQL server for the session (tests/postgres.py), used by
the store and service tests that run on both backends (tests/web/test_postgres.py).
"""

from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, settings

from tests.postgres import PostgresServer, binaries

settings.register_profile(
    "dbn", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True
)
settings.load_profile("dbn")


@pytest.fixture(scope="session")
def postgres_server() -> Iterator[PostgresServer]:
    """A PostgreSQL server on 127.0.0.1 for the whole session; skips where no PostgreSQL
    server binary is installed."""
    bin_dir = binaries()
    if bin_dir is None:
        pytest.skip(
            "no PostgreSQL server binary (initdb, pg_ctl): install Debian's postgresql "
            "package (./scripts/test does) to run the store and service tests on PostgreSQL"
        )
    pytest.importorskip("psycopg", reason="psycopg (the postgres extra) is not installed")
    server = PostgresServer(bin_dir).start()
    try:
        yield server
    finally:
        server.stop()
