"""The shared measures, by hand on small row sequences, the same from CSV strings, and the same
for an episode's summary and its rows."""

from __future__ import annotations

from typing import Any

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.sim.episode import run_episode
from steakhouse.sim.measures import trial_measures


def _rows(*ticks: tuple[str, str, str | None, bool, str | None]) -> list[dict[str, Any]]:
    """(human_action, robot_action, human_subtask, interrupt, subtask_outcome) per tick."""
    return [
        {
            "tick": i,
            "human_action": h,
            "robot_action": r,
            "human_subtask": s,
            "interrupt": x,
            "subtask_outcome": o,
            "kb_gap": i % 3,
            "robot_in_fov": i % 2 == 0,
            "delivered": 0,
            "orders_left": 1,
        }
        for i, (h, r, s, x, o) in enumerate(ticks)
    ]


# meat: 2 moves, then abandoned for onion (an interrupt: both redundant); onion: a move and a
# stay, finished; plate: 1 move, then an interrupt move (redundant), then a direct move while
# idle (an interrupt with nothing pursued); meat again: finished.
ROWS = _rows(
    ("up", "stay", "pickup_meat", False, "active"),
    ("left", "up", "pickup_meat", False, "active"),
    ("down", "up", "pickup_onion", True, "active"),
    ("stay", "stay", "pickup_onion", False, "active"),
    ("interact", "interact", "pickup_onion", False, "done"),
    ("right", "stay", "pickup_plate", False, "active"),
    ("up", "left", None, True, None),
    ("up", "stay", None, True, None),
    ("interact", "stay", "pickup_meat", False, "done"),
)


def test_measures_by_hand() -> None:
    m = trial_measures(ROWS)
    assert m["timesteps"] == 9 and not m["completed"] and m["orders_left"] == 1
    assert m["interruptions"] == 3 and m["interruption_rate"] == pytest.approx(100 * 3 / 9, abs=1e-6)
    assert m["redundant_actions"] == 2 + 1
    assert m["human_actions"] == 8 and m["robot_actions"] == 4 and m["actions"] == 12
    assert m["subtask_changes"] == 3  # meat -> onion -> plate -> meat
    assert m["kb_gap_mean"] == pytest.approx(sum(i % 3 for i in range(9)) / 9, abs=1e-6) and m["kb_gap_max"] == 2
    assert m["robot_in_fov_ticks"] == 5


def test_a_subtask_finished_then_picked_again_is_a_new_pursuit() -> None:
    rows = _rows(
        ("up", "stay", "chop_onion", False, "active"),
        ("interact", "stay", "chop_onion", False, "done"),
        ("up", "stay", "chop_onion", False, "active"),
        ("up", "stay", "pickup_meat", True, "active"),
    )
    assert trial_measures(rows)["redundant_actions"] == 1  # the second chop's move only


def test_order_and_csv_strings_do_not_matter() -> None:
    as_csv = [{k: "" if v is None else str(v) for k, v in r.items()} for r in reversed(ROWS)]
    assert trial_measures(as_csv) == trial_measures(ROWS)


def test_nothing_measured_from_no_rows() -> None:
    m = trial_measures([])
    assert m["timesteps"] == 0 and not m["completed"] and m["interruption_rate"] is None and m["kb_gap_mean"] is None


def test_an_episode_summary_is_its_rows_measures() -> None:
    k = kitchen(resolve_layout("u_shaped_1"))
    result = run_episode(k, make_policy("greedy", k, {}), 4, record=True)
    assert result.trajectory is not None
    m, s = trial_measures(result.trajectory), result.summary()
    for key in (
        "timesteps",
        "completed",
        "robot_actions",
        "human_actions",
        "actions",
        "interruptions",
        "interruption_rate",
        "redundant_actions",
        "kb_gap_mean",
        "kb_gap_max",
    ):
        assert s[key] == m[key], key
    assert s["robot_in_fov"] == m["robot_in_fov_ticks"] and s["human_subtask_changes"] == m["subtask_changes"]
