"""Tick rows of the one tick core: `subtask` becomes `human_subtask`; `interrupt` follows the
shared measures' definition.

Before, a row's `interrupt` was true only when the participant's action was a direct command
(an interrupt move), and the subtask that produced the human's action was stored as `subtask`.
Now the tick core (steakhouse.sim.tick) writes `human_subtask`, and `interrupt` is also true on
a tick where the participant picked a new subtask while the current one was unfinished: the
row names the new subtask, has a `subtask_picked`, and the previous row's `subtask_after` is
another subtask. Both are derived from what old rows already hold, so the upgrade is exact, and
so is the downgrade (old rows' interrupts always had no subtask). Nothing the replay checks
(actions, states, digests, KB) changes.

Revision ID: 0005_tick_rows
Revises: 0004_screening
Create Date: 2026-12-15 19:50:00
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = "0005_tick_rows"
down_revision: str | None = "0004_screening"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Written out here (not imported from the app) so this migration never changes.
JSON = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")
EVENTS = sa.table(
    "events",
    sa.column("id", sa.BigInteger()),
    sa.column("trial_id", sa.String()),
    sa.column("tick", sa.Integer()),
    sa.column("payload", JSON),
)


def new_row(row: dict[str, Any], previous: dict[str, Any] | None) -> dict[str, Any]:
    """An old row in the new format (`previous`: the trial's old row one tick before)."""
    if "human_subtask" in row or "subtask" not in row:
        return row  # already new, or not a trial tick row
    out = dict(row)
    subtask = out.pop("subtask")
    out["human_subtask"] = subtask
    unfinished = previous.get("subtask_after") if previous else None
    switched = subtask is not None and out.get("subtask_picked") is not None and unfinished not in (None, subtask)
    out["interrupt"] = bool(out.get("interrupt")) or switched
    return out


def old_row(row: dict[str, Any], previous: dict[str, Any] | None) -> dict[str, Any]:
    """A new row back in the old format: only direct moves (no subtask) were interrupts."""
    del previous
    if "human_subtask" not in row:
        return row
    out = dict(row)
    subtask = out.pop("human_subtask")
    out["subtask"] = subtask
    out["interrupt"] = bool(out.get("interrupt")) and subtask is None
    return out


def _rewrite(convert: Callable[[dict[str, Any], dict[str, Any] | None], dict[str, Any]]) -> None:
    """Convert every event row, one trial at a time (a trial's rows in tick order)."""
    connection = op.get_bind()
    statement = sa.update(EVENTS).where(EVENTS.c.id == sa.bindparam("event_id")).values(payload=sa.bindparam("p"))
    trials = connection.execute(sa.select(EVENTS.c.trial_id).distinct()).scalars().all()
    for trial_id in trials:
        query = sa.select(EVENTS.c.id, EVENTS.c.payload).where(EVENTS.c.trial_id == trial_id).order_by(EVENTS.c.tick)
        changes, previous = [], None
        for event_id, payload in connection.execute(query).all():
            converted = convert(payload, previous)
            if converted is not payload:
                changes.append({"event_id": event_id, "p": converted})
            previous = payload
        if changes:
            connection.execute(statement, changes)


def upgrade() -> None:
    _rewrite(new_row)


def downgrade() -> None:
    _rewrite(old_row)
