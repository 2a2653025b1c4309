"""Running the Alembic migrations, the only source of the schema.

The migration scripts live in ``migrations/`` at the top of the repository and inside the
installed package (`app.resources`); ``alembic.ini`` there serves the ``alembic`` command
line, `upgrade` serves the service and the tests. `upgrade` holds the store's migration
lock (`app.store.lock.migration_lock`), so two processes starting on a fresh file migrate
one after the other: the second finds the schema at head (on PostgreSQL the lock is an
advisory lock held by the migration's transaction).
"""

from __future__ import annotations

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine

from app.resources import resource_dir
from app.store.lock import lock_migrations, migration_lock

MIGRATIONS = resource_dir("migrations")


def alembic_config() -> Config:
    """An Alembic configuration pointing at the repository's migration scripts."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    return config


def upgrade(engine: Engine, revision: str = "head") -> None:
    """Bring the database behind `engine` to `revision` (normally the newest)."""
    config = alembic_config()
    with (
        migration_lock(engine.url.render_as_string(hide_password=False)),
        engine.begin() as connection,
    ):
        lock_migrations(connection)
        config.attributes["connection"] = connection
        command.upgrade(config, revision)
