"""Migration 0005_tick_rows on both databases: a trial stored before the tick core (the fixture
of tests/sim/test_stored_trials.py) is rewritten to the new row format, replays bit for bit
after the upgrade, and the downgrade gives back exactly the rows that were stored."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import sqlalchemy as sa
from steakhouse.agents.context import kitchen
from steakhouse.domain.layout import resolve_layout
from steakhouse.server.game.metrics import trial_metrics
from steakhouse.sim.replay import replay
from steakhouse.store.db import make_engine
from steakhouse.store.migrate import downgrade, upgrade

FIXTURE = Path(__file__).parents[1] / "sim" / "fixtures" / "trial_before_tick_core.json"
BEFORE = "0004_screening"
OWNERS = {"study_id": 1, "study_version_id": 1, "participant_id": "p_old", "trial_id": "t_old"}
# Metrics whose definition did not change (interruptions did: see the migration).
UNCHANGED = (
    "timesteps",
    "completed",
    "delivered",
    "orders_left",
    "end_reason",
    "subtask_picks",
    "subtask_changes",
    "kb_gap_mean",
    "kb_gap_max",
    "robot_in_fov_ticks",
    "robot_in_fov_fraction",
    "deadline_misses",
    "planner_ms_p50",
    "planner_ms_p95",
    "lateness_ms_p50",
    "lateness_ms_p99",
    "lateness_ms_max",
    "pauses",
    "paused_s",
)
IDS = {"studies": 1, "study_versions": 1, "participants": "p_old", "trials": "t_old"}


def _filler(column: sa.Column[Any]) -> Any:
    """Any value the column accepts: only the events matter here, the rest must merely exist."""
    if column.name in OWNERS:
        return OWNERS[column.name]
    kind = column.type
    if isinstance(kind, sa.DateTime):
        return datetime(2026, 12, 15, tzinfo=UTC)
    if isinstance(kind, sa.Boolean):
        return False
    if isinstance(kind, sa.Integer | sa.Float | sa.Numeric):
        return 1
    if isinstance(kind, sa.JSON):
        return {}
    return "x"


def _store_old_trial(url: str, rows: list[dict[str, Any]]) -> None:
    """The schema as of revision 0001, one trial with the old rows in it (reflected, so this
    helper follows that schema, not today's models)."""
    engine = make_engine(url)
    try:
        meta = sa.MetaData()
        meta.reflect(engine, only=["studies", "study_versions", "participants", "trials", "events"])
        stored_at = datetime(2026, 12, 15, tzinfo=UTC)
        with engine.begin() as conn:
            for name, key in IDS.items():
                table = meta.tables[name]
                values = {c.name: _filler(c) for c in table.columns if not c.nullable and c.name != "id"}
                conn.execute(table.insert().values(id=key, **values))
            if not rows:
                return
            conn.execute(
                meta.tables["events"].insert(),
                [{"trial_id": "t_old", "tick": r["tick"], "payload": r, "created_at": stored_at} for r in rows],
            )
    finally:
        engine.dispose()


def _payloads(url: str) -> list[dict[str, Any]]:
    engine = make_engine(url)
    try:
        with engine.connect() as conn:
            events = sa.Table("events", sa.MetaData(), autoload_with=conn)
            return [r.payload for r in conn.execute(sa.select(events.c.payload).order_by(events.c.tick))]
    finally:
        engine.dispose()


def test_old_rows_upgrade_replay_bit_for_bit_and_downgrade_exactly(empty_db_url: str) -> None:
    trial = json.loads(FIXTURE.read_text(encoding="utf-8"))["server_trial"]
    old = trial["rows"]
    upgrade(empty_db_url, revision=BEFORE)
    _store_old_trial(empty_db_url, old)

    upgrade(empty_db_url)
    new = _payloads(empty_db_url)
    assert len(new) == len(old)
    assert all("subtask" not in r and r["human_subtask"] == o["subtask"] for r, o in zip(new, old, strict=True))
    result = replay(kitchen(resolve_layout(trial["layout"])), trial["seed"], new)
    assert result.ok, result.mismatches[:3]
    assert [t.digest for t in result.ticks] == [o["digest"] for o in old]
    assert [t.human_outcome for t in result.ticks] == [o["subtask_outcome"] for o in old]
    # Interrupt moves stay interrupts; a new subtask picked while one was unfinished becomes one.
    moves = sum(bool(o["interrupt"]) for o in old)
    switches = [r for r in new if r["interrupt"] and r["human_subtask"] is not None]
    assert moves == trial["metrics"]["interruptions"] and len(switches) == 2
    metrics = trial_metrics(new)
    assert metrics["interruptions"] == moves + len(switches)
    assert {k: metrics[k] for k in UNCHANGED} == {k: trial["metrics"][k] for k in UNCHANGED}
    assert all(r["subtask_picked"] == r["human_subtask"] for r in switches)

    downgrade(empty_db_url, revision=BEFORE)
    assert _payloads(empty_db_url) == old


def test_dropping_planner_effective_keeps_a_substitute_in_the_metrics(empty_db_url: str) -> None:
    """Migration 0006: a trial that ran a substitute planner keeps that fact, and back."""
    upgrade(empty_db_url, revision="0005_tick_rows")
    _store_old_trial(empty_db_url, [])
    engine = make_engine(empty_db_url)
    try:
        with engine.begin() as conn:
            conn.execute(
                sa.text("UPDATE trials SET planner = 'fov_aware', planner_effective = 'greedy', metrics = :m"),
                {"m": json.dumps({"timesteps": 3})},
            )
        upgrade(empty_db_url)
        with engine.connect() as conn:
            trials = sa.Table("trials", sa.MetaData(), autoload_with=conn)
            assert "planner_effective" not in trials.c
            kept = conn.execute(sa.select(trials.c.metrics)).scalar_one()
            assert kept == {"timesteps": 3, "planner_effective": "greedy"}
        downgrade(empty_db_url, revision="0005_tick_rows")
        with engine.connect() as conn:
            trials = sa.Table("trials", sa.MetaData(), autoload_with=conn)
            row = conn.execute(sa.select(trials.c.planner_effective, trials.c.metrics)).one()
            assert row.planner_effective == "greedy" and row.metrics == {"timesteps": 3}
    finally:
        engine.dispose()
