"""Browser and connection check before consent: its figures per participant, and no order
while screened out.

A participant who fails the check is kept (status `screened_out`, with the reason) but holds no
counterbalancing order, so `order_index` and `order_key` become nullable.

Revision ID: 0004_screening
Revises: 0003_leases
Create Date: 2026-12-15 19:50:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004_screening"
down_revision: str | None = "0003_leases"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Column types written out here (not imported from the app) so this migration never changes.
CHECK_COLUMNS: tuple[tuple[str, sa.types.TypeEngine], ...] = (
    ("check_result", sa.String(length=10)),
    ("check_reason", sa.Text()),
    ("check_rtt_ms", sa.Float()),
    ("check_window_width", sa.Integer()),
    ("check_window_height", sa.Integer()),
    ("check_webgl", sa.Boolean()),
    ("check_touch", sa.Boolean()),
    ("check_ua_family", sa.String(length=40)),
    ("checked_at", sa.DateTime(timezone=True)),
)


def upgrade() -> None:
    with op.batch_alter_table("participants") as batch:
        batch.alter_column("order_index", existing_type=sa.Integer(), nullable=True)
        batch.alter_column("order_key", existing_type=sa.String(length=1000), nullable=True)
        for name, type_ in CHECK_COLUMNS:
            batch.add_column(sa.Column(name, type_, nullable=True))
        batch.add_column(sa.Column("check_attempts", sa.Integer(), nullable=False, server_default="0"))


def downgrade() -> None:
    # Screened-out participants hold no order and cannot go back into a NOT NULL column.
    op.execute("DELETE FROM participants WHERE order_index IS NULL")
    with op.batch_alter_table("participants") as batch:
        batch.drop_column("check_attempts")
        for name, _ in reversed(CHECK_COLUMNS):
            batch.drop_column(name)
        batch.alter_column("order_key", existing_type=sa.String(length=1000), nullable=False)
        batch.alter_column("order_index", existing_type=sa.Integer(), nullable=False)
