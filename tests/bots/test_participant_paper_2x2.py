"""Issue 5's done criterion: a scripted bot plays studies/paper_2x2.toml from entry to the
completion code over websockets, on SQLite and PostgreSQL. Every frame it saw is checked against
the stored true state (mask, robot visibility, tile contents, blinding); every stored trial
re-simulates bit for bit from its stored inputs; the stored metrics have every field."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Iterator
from typing import Any

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.bots.participant import ModelParticipant
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import WorldState, initial_state
from steakhouse.server.game.frames import station_object, station_state
from steakhouse.sim.replay import replay
from steakhouse.study.config import load_study

from tests.server.masking import assert_blind, assert_masked
from tests.server.wsclient import admin_trial, stored_events
from tests.utils.server import REPO, LiveServer, live_server

PAPER = load_study(REPO / "studies" / "paper_2x2.toml")
METRICS = (
    "timesteps",
    "completed",
    "interruptions",
    "subtask_changes",
    "kb_gap_mean",
    "kb_gap_max",
    "robot_in_fov_ticks",
    "planner_ms_p50",
    "planner_ms_p95",
    "deadline_misses",
    "lateness_ms_p99",
)


@pytest.fixture
def paper_server(fresh_db_url: str) -> Iterator[LiveServer]:
    with live_server(fresh_db_url, tick_hz=60) as server:  # the repository's studies/
        yield server


def _true_state(rows: list[dict[str, Any]], tick: int, layout_name: str) -> WorldState:
    """The state a frame at `tick` showed: after the step of row tick-1 (or the initial one)."""
    if tick == 0:
        return initial_state(resolve_layout(layout_name))
    return WorldState.from_dict(rows[tick - 1]["state"])


def test_a_bot_plays_paper_2x2_from_entry_to_completion_code(paper_server: LiveServer) -> None:
    bot = ModelParticipant(paper_server.base_url, "paper_2x2", "paper-bot-1", seed=1, keep_frames=True)
    report = asyncio.run(bot.run())
    assert report.ok, report.error
    assert report.completion_code == PAPER.completion.code
    assert len(report.trials) == 1 + len(PAPER.conditions)
    assert report.questionnaires == len(PAPER.conditions)  # none after the practice
    planners = set()
    for played in report.trials:
        assert played.end is not None and played.end["status"] == "done"
        assert_blind(json.dumps(played.end))
        detail = admin_trial(paper_server, played.trial_id)
        planners.add(detail["planner"])
        rows = stored_events(paper_server, played.trial_id)
        assert [r["tick"] for r in rows] == list(range(len(rows))) and rows[-1]["done"]
        assert detail["status"] == "done" and detail["last_tick"] == len(rows)
        for key in METRICS:
            assert key in detail["metrics"], key
        assert detail["metrics"]["timesteps"] == len(rows) == played.end["summary"]["timesteps"]
        layout = resolve_layout(detail["layout"])
        assert replay(kitchen(layout), detail["seed"], rows).ok
        frames = bot.frames[played.trial_id]
        assert frames and frames[-1]["status"] == "done"
        for frame in frames:
            assert_blind(json.dumps(frame))
            truth = _true_state(rows, frame["tick"], detail["layout"])
            assert_masked(frame, PAPER.fov_degrees, robot_pos=truth.robot.pos)
            assert tuple(frame["human"]["pos"]) == truth.human.pos
            for tile in frame["visible"]:
                pos = tuple(tile["pos"])
                station = station_state(layout, truth, pos)
                expected = station_object(station) if station else truth.counter_at(pos)
                assert tile["object"] == expected, (frame["tick"], pos)
    assert planners == {"greedy", *PAPER.factors.planner}
