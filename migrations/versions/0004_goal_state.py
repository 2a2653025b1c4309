"""goal state: a failed status, the reason it failed and a version per goal

Revision ID: 0004_goal_state
Revises: 0003_persist
Create Date: 2026-12-16
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004_goal_state"
down_revision: str | None = "0003_persist"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

OLD = ("new", "active", "completed", "cancelled")
NEW = (*OLD, "failed")


def _status(values: tuple[str, ...]) -> sa.Enum:
    return sa.Enum(
        *values, name="goal_status", native_enum=False, create_constraint=True, length=16
    )


def upgrade() -> None:
    with op.batch_alter_table("goals", schema=None) as batch_op:
        batch_op.add_column(sa.Column("reason", sa.Text(), nullable=True))
        batch_op.add_column(sa.Column("version", sa.Integer(), nullable=False, server_default="1"))
        batch_op.alter_column(
            "status", existing_type=_status(OLD), type_=_status(NEW), existing_nullable=False
        )


def downgrade() -> None:
    op.execute("UPDATE goals SET status = 'active' WHERE status = 'failed'")
    with op.batch_alter_table("goals", schema=None) as batch_op:
        batch_op.alter_column(
            "status", existing_type=_status(NEW), type_=_status(OLD), existing_nullable=False
        )
        batch_op.drop_column("version")
        batch_op.drop_column("reason")
