"""Trials recorded before the tick core replay bit for bit through it.

The fixture was recorded with main's code before the change (commit b009451): a real server
trial (a bot over the websocket: picks, interrupt moves, two new subtasks picked while one was
unfinished; its stored events and metrics as the admin API returned them) and a recorded sim
episode (the old trajectory format, {"state", "human", "robot", …} with the state before each
step, and its summary). See tests/store/test_migration_tick_rows.py for the same rows through
the Alembic migration on both databases.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import WorldState
from steakhouse.sim.episode import run_episode
from steakhouse.sim.replay import replay

FIXTURE = Path(__file__).parent / "fixtures" / "trial_before_tick_core.json"
@pytest.fixture(scope="module")
def recorded() -> dict[str, Any]:
    return json.loads(FIXTURE.read_text(encoding="utf-8"))


def test_a_server_trial_stored_before_the_change_replays_bit_for_bit(recorded: dict[str, Any]) -> None:
    trial = recorded["server_trial"]
    rows = trial["rows"]
    k = kitchen(resolve_layout(trial["layout"]))
    result = replay(k, trial["seed"], rows)
    assert result.ok, result.mismatches[:3]
    assert len(result.ticks) == len(rows) == trial["metrics"]["timesteps"]
    for row, tick in zip(rows, result.ticks, strict=True):
        assert tick.digest == row["digest"]
        assert tick.state == WorldState.from_dict(row["state"])
        new = tick.to_row()
        # (the subtask and its outcome are in old rows under another name until the migration)
        for key in ("kb", "kb_gap", "fov", "robot_in_fov", "events", "delivered", "orders_left"):
            assert new[key] == row[key], (row["tick"], key)


def test_a_sim_episode_recorded_before_the_change_is_reproduced(recorded: dict[str, Any]) -> None:
    old = recorded["sim_episode"]
    k = kitchen(resolve_layout(old["layout"]))
    horizon = len(old["trajectory"])
    new = run_episode(k, make_policy(old["planner"], k, {}), old["seed"], horizon=horizon, record=True)
    assert new.digest == old["summary"]["digest"]
    assert new.trajectory is not None
    # The old record held the state before each step, the new one the state after.
    assert [r["state"] for r in new.trajectory[:-1]] == [r["state"] for r in old["trajectory"][1:]]
    assert [(r["human_action"], r["robot_action"]) for r in new.trajectory] == [
        (r["human"], r["robot"]) for r in old["trajectory"]
    ]
    summary = new.summary()
    timing = ("decision_ms_p50", "decision_ms_p95", "decision_ms_max")
    assert {k: summary[k] for k in old["summary"] if k not in timing} == {
        k: v for k, v in old["summary"].items() if k not in timing
    }
