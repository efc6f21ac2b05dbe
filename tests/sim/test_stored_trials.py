"""Trials recorded before the tick core replay bit for bit through it.

The fixture was recorded with main's code before the change (commit b009451): a real server
trial (a bot over the websocket: picks, interrupt moves, two new subtasks picked while one was
unfinished; its stored events and metrics as the admin API returned them) and a recorded sim
episode (the old trajectory format, {"state", "human", "robot", "subtask", …} with the state
before each step, and its summary). See tests/store/test_migration_tick_rows.py for the same rows through
the Alembic migration on both databases.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import WorldState
from steakhouse.sim.measures import trial_measures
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


def test_a_sim_episode_recorded_before_the_change_replays_bit_for_bit(recorded: dict[str, Any]) -> None:
    """The simulated human has changed since (seeded tie-breaks), so the episode is replayed from
    its recorded actions, not re-run: same states, same chained digest, same measures."""
    old = recorded["sim_episode"]
    k = kitchen(resolve_layout(old["layout"]))
    trajectory = old["trajectory"]
    rows = [
        {"tick": r["state"]["tick"], "human_action": r["human"], "robot_action": r["robot"]}
        | {"human_subtask": r["subtask"]}
        for r in trajectory
    ]
    result = replay(k, old["seed"], rows)  # that human's actions were its subtask's step: checked too
    assert result.ok, result.mismatches[:3]
    assert [t.state.to_dict() for t in result.ticks[:-1]] == [r["state"] for r in trajectory[1:]]
    assert result.digest == old["summary"]["digest"]
    m = trial_measures([t.to_row() for t in result.ticks])
    summary = old["summary"]
    assert (m["timesteps"], m["completed"]) == (summary["timesteps"], summary["completed"])
    assert (m["human_actions"], m["robot_actions"]) == (summary["human_actions"], summary["robot_actions"])
    assert (m["kb_gap_mean"], m["kb_gap_max"]) == (summary["kb_gap_mean"], summary["kb_gap_max"])
    assert m["robot_in_fov_ticks"] == summary["robot_in_fov"]
    assert m["subtask_changes"] == summary["human_subtask_changes"]
