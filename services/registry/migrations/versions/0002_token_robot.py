"""Tokens may be bound to a robot: ``tokens.robot`` (nullable; unbound tokens keep working).

A robot-bound token reports executions for its own robot only (``services.api.routes_runs``).
The column is added only if missing: a database made by ``create_all`` already has it.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-18
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _columns() -> set[str]:
    return {column["name"] for column in sa.inspect(op.get_bind()).get_columns("tokens")}


def upgrade() -> None:
    if "robot" not in _columns():
        op.add_column("tokens", sa.Column("robot", sa.String(length=64), nullable=True))


def downgrade() -> None:
    if "robot" in _columns():
        with op.batch_alter_table("tokens") as batch:
            batch.drop_column("robot")
