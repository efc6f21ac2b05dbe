"""Trials remember the participant's view (top_down | first_person).

The view can be a study factor (within or between subject), so each trial stores the level it
was assigned, like `planner` and `layout`. Existing trials were all played top-down.

Revision ID: 0002_trial_view
Revises: 0001
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002_trial_view"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("trials") as batch:
        batch.add_column(sa.Column("view", sa.String(length=20), nullable=False, server_default="top_down"))


def downgrade() -> None:
    with op.batch_alter_table("trials") as batch:
        batch.drop_column("view")
