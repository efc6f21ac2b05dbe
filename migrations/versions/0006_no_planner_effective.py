"""Trials lose `planner_effective`: the engine has every contract planner, so the old fallback
(a study planner the engine lacked ran as greedy) is gone and a trial runs its `planner`.

No stored fact is lost: a trial that did run a substitute keeps it in its metrics JSON
(`metrics.planner_effective`), and the downgrade puts it back in the column.

Revision ID: 0006_no_planner_effective
Revises: 0005_tick_rows
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = "0006_no_planner_effective"
down_revision: str | None = "0005_tick_rows"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Written out here (not imported from the app) so this migration never changes.
JSON = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")


def _trials(*extra: sa.ColumnClause) -> sa.TableClause:
    return sa.table("trials", sa.column("id", sa.String()), sa.column("planner", sa.String()),
                    sa.column("metrics", JSON), *extra)


def upgrade() -> None:
    connection = op.get_bind()
    trials = _trials(sa.column("planner_effective", sa.String()))
    query = sa.select(trials.c.id, trials.c.metrics, trials.c.planner_effective).where(
        trials.c.planner_effective != trials.c.planner
    )
    for trial_id, metrics, effective in connection.execute(query).all():
        kept = {**(metrics or {}), "planner_effective": effective}
        connection.execute(sa.update(trials).where(trials.c.id == trial_id).values(metrics=kept))
    # Plain ALTER TABLE (SQLite >= 3.35 has DROP COLUMN): batch mode would rebuild `trials`, and
    # dropping the old table would cascade to every event row on SQLite.
    op.execute("ALTER TABLE trials DROP COLUMN planner_effective")


def downgrade() -> None:
    op.add_column("trials", sa.Column("planner_effective", sa.String(length=64), nullable=False, server_default=""))
    connection = op.get_bind()
    trials = _trials(sa.column("planner_effective", sa.String()))
    connection.execute(sa.update(trials).values(planner_effective=trials.c.planner))
    for trial_id, metrics in connection.execute(sa.select(trials.c.id, trials.c.metrics)).all():
        if metrics and "planner_effective" in metrics:
            rest = {k: v for k, v in metrics.items() if k != "planner_effective"}
            values = {"planner_effective": metrics["planner_effective"], "metrics": rest}
            connection.execute(sa.update(trials).where(trials.c.id == trial_id).values(**values))
