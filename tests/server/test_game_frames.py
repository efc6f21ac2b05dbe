"""The participant frame is masked: property test over random seeded trajectories.

For every frame: recompute the cone from the frame's own human pos/facing and check the listed
tiles are exactly it, the robot appears iff it stands inside it, station state only on listed
tiles, and no planner name or robot plan in the JSON text.
"""

from __future__ import annotations

import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from steakhouse.agents.context import kitchen
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import ACTIONS
from steakhouse.domain.subtasks import available
from steakhouse.perception.fov import FovConfig
from steakhouse.perception.task_offer import offered
from steakhouse.server.game.frames import station_object, station_state
from steakhouse.server.game.trial_runner import DecisionResult, TrialRunner

from tests.server.masking import assert_blind, assert_masked

LAYOUTS = ("practice", "island_1", "u_shaped_3", "peninsula_2")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    layout=st.sampled_from(LAYOUTS),
    seed=st.integers(0, 2**31 - 1),
    degrees=st.sampled_from([60.0, 90.0, 120.0, 200.0, 360.0]),
)
def test_every_frame_shows_exactly_the_fov(layout: str, seed: int, degrees: float) -> None:
    k = kitchen(resolve_layout(layout), FovConfig(degrees=degrees), 3)
    runner = TrialRunner(k, seed=seed, max_ticks=120)
    rng = np.random.default_rng(seed)
    while not runner.over:
        frame = runner.frame(status="running")
        assert_masked(frame, degrees, robot_pos=runner.state.robot.pos)
        text = json.dumps(frame)
        assert_blind(text)
        shown = {tuple(t["pos"]) for t in frame["visible"]}
        for tile in frame["visible"]:
            pos = tuple(tile["pos"])
            station = station_state(k.layout, runner.state, pos)
            if station is not None:
                assert tile["station"] == station and tile["object"] == station_object(station)
            else:
                assert tile["object"] == runner.state.counter_at(pos)
        # Nothing off-screen leaks: every position in the JSON text belongs to a shown tile,
        # the human, or a visible robot.
        assert {tuple(p) for p in _positions(frame)} <= shown | {tuple(frame["human"]["pos"])}
        # The buttons: startable with what the participant holds, filtered by their KB only.
        assert frame["subtasks"] == offered(k.knowledge, runner.kb, runner.state.human.holding)
        assert set(frame["subtasks"]) <= set(available(runner.state.human.holding))
        roll = rng.random()
        if roll < 0.15:
            runner.interrupt(ACTIONS[int(rng.integers(len(ACTIONS)))].label)
        elif roll < 0.5 and frame["human"]["subtask"] is None:
            runner.pick(str(rng.choice(frame["subtasks"])))
        # The robot moves at random, so it visits every part of the kitchen.
        req = runner.decision_request()
        result = DecisionResult(req.tick, ACTIONS[int(rng.integers(len(ACTIONS)))], None, {}, 0.0)
        runner.advance(runner.human_move(), runner.robot_move(result, planner_ms=0.1))


def _positions(frame: dict) -> list[list[int]]:
    out = [t["pos"] for t in frame["visible"]]
    if frame["robot"] is not None:
        out.append(frame["robot"]["pos"])
    return out


def test_frame_has_the_contract_fields() -> None:
    k = kitchen(resolve_layout("practice"))
    frame = TrialRunner(k, seed=1, max_ticks=10).frame(status="running")
    for key in ("tick", "status", "width", "height", "human", "robot", "visible", "orders_left", "subtasks"):
        assert key in frame
    assert frame["type"] == "frame" and frame["status"] == "running"
    assert set(frame["human"]) == {"pos", "facing", "holding", "subtask"}
    assert frame["width"] == 9 and frame["height"] == 6
    assert frame["delivered"] == 0 and frame["orders_left"] == 2


def test_admin_frame_has_the_full_state() -> None:
    k = kitchen(resolve_layout("island_1"))
    runner = TrialRunner(k, seed=3, max_ticks=10)
    frame = runner.admin_frame(trial_id="t", status="running", planner="fov_aware", extra={})
    assert frame["robot"] is not None and frame["planner"] == "fov_aware"
    assert frame["state"] == runner.state.to_dict()
    assert len(frame["grid"]) == k.layout.height
    non_floor = sum(1 for row in k.layout.grid for ch in row if ch != " ")
    assert len(frame["tiles"]) == non_floor
