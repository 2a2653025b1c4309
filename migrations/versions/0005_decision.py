"""decision records: a compact record per tick, structures written when they change, past
snapshots and the full command log (what-if and fork at a past tick), fork origins

Revision ID: 0005_decision
Revises: 0004_goal_state
Create Date: 2026-12-16
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005_decision"
down_revision: str | None = "0004_goal_state"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _run_table(name: str, *columns: sa.Column[object]) -> None:
    op.create_table(
        name,
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.Column("tick", sa.Integer(), nullable=False),
        *columns,
        sa.ForeignKeyConstraint(
            ["run_id"], ["runs.id"], name=op.f(f"fk_{name}_run_id_runs"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f(f"pk_{name}")),
    )
    with op.batch_alter_table(name, schema=None) as batch_op:
        batch_op.create_index(batch_op.f(f"ix_{name}_run_id"), ["run_id"], unique=False)


def upgrade() -> None:
    with op.batch_alter_table("runs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("origin_run_id", sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column("origin_tick", sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column("overrides", sa.JSON(), nullable=True))
    with op.batch_alter_table("ticks", schema=None) as batch_op:
        batch_op.add_column(sa.Column("record", sa.JSON(), nullable=True))
    _run_table(
        "structures",
        sa.Column("kind", sa.String(length=16), nullable=False),
        sa.Column("data", sa.JSON(), nullable=False),
    )
    _run_table(
        "snapshots",
        sa.Column("commands_through", sa.Integer(), nullable=False),
        sa.Column("snapshot", sa.JSON(), nullable=False),
        sa.Column("created", sa.DateTime(), nullable=False),
    )
    _run_table(
        "command_log",
        sa.Column("command", sa.String(length=16), nullable=False),
        sa.Column("goal", sa.String(length=500), nullable=False),
        sa.Column("motivation", sa.Float(), nullable=True),
        sa.Column("created", sa.DateTime(), nullable=False),
    )


def downgrade() -> None:
    for name in ("command_log", "snapshots", "structures"):
        with op.batch_alter_table(name, schema=None) as batch_op:
            batch_op.drop_index(batch_op.f(f"ix_{name}_run_id"))
        op.drop_table(name)
    with op.batch_alter_table("ticks", schema=None) as batch_op:
        batch_op.drop_column("record")
    with op.batch_alter_table("runs", schema=None) as batch_op:
        batch_op.drop_column("overrides")
        batch_op.drop_column("origin_tick")
        batch_op.drop_column("origin_run_id")
