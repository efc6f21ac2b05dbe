"""Per-trial metrics from event rows: hand-checked values, and the same from CSV-like strings."""

from __future__ import annotations

import json
from typing import Any

import pytest
from steakhouse.server.game import memory_codec
from steakhouse.server.game.metrics import participant_summary, percentile, trial_metrics


def _row(tick: int, **kw: Any) -> dict[str, Any]:
    base = {
        "tick": tick,
        "interrupt": False,
        "human_subtask": None,
        "subtask_picked": None,
        "kb_gap": 0,
        "robot_in_fov": False,
        "deadline_miss": False,
        "planner_ms": 1.0,
        "lateness_ms": 0.5,
        "delivered": 0,
        "orders_left": 2,
        "end_reason": None,
    }
    base.update(kw)
    return base


ROWS = [
    _row(0, human_subtask="pickup_meat", subtask_picked="pickup_meat", kb_gap=1, planner_ms=2.0),
    _row(1, human_subtask="pickup_meat", kb_gap=3, robot_in_fov=True, planner_ms=4.0),
    _row(2, interrupt=True, kb_gap=2, deadline_miss=True, planner_ms=None, lateness_ms=7.0),
    _row(
        3,
        human_subtask="pickup_onion",
        subtask_picked="pickup_onion",
        robot_in_fov=True,
        planner_ms=6.0,
        pauses=[{"seconds": 2.5}],
    ),
    _row(
        4,
        human_subtask="pickup_meat",
        subtask_picked="pickup_meat",
        delivered=2,
        orders_left=0,
        end_reason="completed",
        planner_ms=8.0,
        lateness_ms=1.5,
    ),
]


def test_metrics_by_hand() -> None:
    m = trial_metrics(ROWS)
    assert m["timesteps"] == 5 and m["completed"] and m["delivered"] == 2 and m["end_reason"] == "completed"
    assert m["interruptions"] == 1 and m["subtask_picks"] == 3
    assert m["subtask_changes"] == 2  # meat -> onion -> meat (the interrupt tick has no subtask)
    assert m["kb_gap_mean"] == pytest.approx(6 / 5) and m["kb_gap_max"] == 3
    assert m["robot_in_fov_ticks"] == 2 and m["robot_in_fov_fraction"] == pytest.approx(0.4)
    assert m["deadline_misses"] == 1
    assert m["planner_ms_p50"] == pytest.approx(5.0)  # answered: 2, 4, 6, 8
    assert m["planner_ms_p95"] == pytest.approx(7.7)
    assert m["lateness_ms_max"] == pytest.approx(7.0)
    assert m["pauses"] == 1 and m["paused_s"] == pytest.approx(2.5)


def test_metrics_from_csv_strings_match() -> None:
    as_csv = [
        {k: ("" if v is None else json.dumps(v) if isinstance(v, list) else str(v)) for k, v in r.items()} for r in ROWS
    ]
    assert trial_metrics(as_csv) == trial_metrics(ROWS)


def test_metrics_of_nothing() -> None:
    m = trial_metrics([])
    assert m["timesteps"] == 0 and not m["completed"] and m["kb_gap_mean"] is None


def test_percentile_matches_numpy_linear() -> None:
    import numpy as np

    values = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0]
    for q in (0, 50, 95, 99, 100):
        assert percentile(values, q) == pytest.approx(float(np.percentile(values, q)))


def test_participant_summary_is_blind() -> None:
    summary = participant_summary(trial_metrics(ROWS), orders=2)
    assert summary == {"completed": True, "delivered": 2, "orders": 2, "timesteps": 5, "reason": "completed"}


def test_memory_codec_round_trips_planner_memory_and_refuses_foreign_classes() -> None:
    from steakhouse.agents.context import kitchen
    from steakhouse.agents.registry import make_policy
    from steakhouse.domain.layout import resolve_layout
    from steakhouse.domain.state import initial_state

    k = kitchen(resolve_layout("practice"))
    memory = make_policy("fov_aware", k).initial_memory(initial_state(k.layout))
    stored = json.loads(json.dumps(memory_codec.encode(memory)))
    assert memory_codec.decode(stored) == memory
    with pytest.raises(memory_codec.MemoryCodecError):
        memory_codec.decode({"__dataclass__": "subprocess:Popen", "fields": {"args": ["true"]}})
    with pytest.raises(memory_codec.MemoryCodecError):
        memory_codec.decode({"__dataclass__": "steakhouse.domain.state:Action", "fields": {}})
    with pytest.raises(memory_codec.MemoryCodecError):
        memory_codec.encode(object())
