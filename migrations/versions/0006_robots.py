"""robots: several robots per store (runs.robot); PostgreSQL column types

Every run belongs to a robot (``runs.robot``, "default" for the runs made before); a
service continues its own robot's newest run. On PostgreSQL the JSON columns queried by
the service become JSONB (the agent snapshot stays ``json``: its key order matters) and
``runs.seed`` becomes BIGINT (seeds are signed 64-bit; INTEGER there is 32-bit). SQLite
needs neither: its JSON is text and its INTEGER is 64-bit.

Revision ID: 0006_robots
Revises: 0005_decision
Create Date: 2026-12-16
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = "0006_robots"
down_revision: str | None = "0005_decision"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

JSONB_COLUMNS = {
    "tags": ("raw",),
    "behaviours": ("preconditions", "add", "delete", "action"),
    "ticks": ("energies", "goal_changes", "record"),
    "runs": ("overrides",),
    "structures": ("data",),
}


def _postgresql() -> bool:
    return op.get_bind().dialect.name == "postgresql"


def upgrade() -> None:
    with op.batch_alter_table("runs", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("robot", sa.String(length=64), nullable=False, server_default="default")
        )
        batch_op.create_index(batch_op.f("ix_runs_robot"), ["robot"], unique=False)
    if not _postgresql():
        return
    op.alter_column("runs", "seed", type_=sa.BigInteger(), existing_type=sa.Integer())
    for table, columns in JSONB_COLUMNS.items():
        for column in columns:
            op.alter_column(
                table,
                column,
                type_=postgresql.JSONB(),
                existing_type=sa.JSON(),
                postgresql_using=f'"{column}"::jsonb',
            )


def downgrade() -> None:
    if _postgresql():
        for table, columns in JSONB_COLUMNS.items():
            for column in columns:
                op.alter_column(
                    table,
                    column,
                    type_=sa.JSON(),
                    existing_type=postgresql.JSONB(),
                    postgresql_using=f'"{column}"::json',
                )
        op.alter_column("runs", "seed", type_=sa.Integer(), existing_type=sa.BigInteger())
    with op.batch_alter_table("runs", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_runs_robot"))
        batch_op.drop_column("robot")
