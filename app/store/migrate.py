"""Running the Alembic migrations, the only source of the schema.

The migration scripts live in ``migrations/`` at the top of the repository and inside the
installed package (`app.resources`); ``alembic.ini`` there serves the ``alembic`` command
line, `upgrade` serves the service and the tests.
"""

from __future__ import annotations

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine

from app.resources import resource_dir

MIGRATIONS = resource_dir("migrations")


def alembic_config() -> Config:
    """An Alembic configuration pointing at the repository's migration scripts."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    return config


def upgrade(engine: Engine, revision: str = "head") -> None:
    """Bring the database behind `engine` to `revision` (normally the newest)."""
    config = alembic_config()
    with engine.begin() as connection:
        config.attributes["connection"] = connection
        command.upgrade(config, revision)
