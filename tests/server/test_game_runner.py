"""The trial state machine without I/O: inputs, fallbacks, replay, snapshot/resume."""

from __future__ import annotations

import json
from typing import Any

import pytest
from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import Action
from steakhouse.server.game.messages import MessageError
from steakhouse.server.game.trial_runner import DecisionResult, TrialRunner
from steakhouse.sim.measures import trial_measures
from steakhouse.sim.replay import replay


def _play(runner: TrialRunner, policy: Any, *, ticks: int | None = None, miss_every: int = 0) -> list[dict]:
    """Drive the runner like the manager does; the human picks the first offered subtask."""
    rows = []
    while not runner.over and (ticks is None or len(rows) < ticks):
        frame = runner.frame(status="running")
        if frame["human"]["subtask"] is None:
            holding = frame["human"]["holding"]
            empty_handed = ("pickup_meat", "pickup_onion", "pickup_plate")[runner.state.tick % 3]
            runner.pick(frame["subtasks"][0] if holding else empty_handed)
        req = runner.decision_request()
        memory = policy.initial_memory(req.state) if req.fresh_memory else req.memory
        decision = policy.decide(req.state, memory, req.events, make_rng(req.tick, "robot", req.tick))
        missed = miss_every and req.tick % miss_every == miss_every - 1
        result = None if missed else DecisionResult(req.tick, decision.action, decision.memory, decision.info, 0.1)
        rows.append(runner.advance(runner.human_move(), runner.robot_move(result, planner_ms=0.5)))
    return rows


@pytest.fixture(scope="module")
def practice() -> Kitchen:
    return kitchen(resolve_layout("practice"))


def test_a_greedy_trial_completes_and_replays(practice: Kitchen) -> None:
    policy = make_policy("greedy", practice)
    runner = TrialRunner(practice, seed=11, max_ticks=250)
    rows = _play(runner, policy)
    assert runner.end_reason == "completed" and rows[-1]["done"]
    assert [r["tick"] for r in rows] == list(range(len(rows)))
    json.dumps(rows)  # every row is JSON as stored
    result = replay(practice, 11, json.loads(json.dumps(rows)))
    assert result.ok and result.final == runner.state


def test_replay_detects_a_changed_action(practice: Kitchen) -> None:
    rows = _play(TrialRunner(practice, seed=5, max_ticks=250), make_policy("greedy", practice), ticks=40)
    moved = next(i for i, r in enumerate(rows) if r["robot_action"] in ("up", "down", "left", "right"))
    tampered = [dict(r) for r in rows]
    tampered[moved]["robot_action"] = "stay"
    result = replay(practice, 5, tampered)
    assert not result.ok and result.mismatches[0].tick == moved and result.mismatches[0].what == "digest"


def test_replay_rederives_the_human_subtask_step(practice: Kitchen) -> None:
    rows = _play(TrialRunner(practice, seed=6, max_ticks=250), make_policy("greedy", practice), ticks=30)
    i = next(i for i, r in enumerate(rows) if r["human_subtask"] and r["human_action"] != "interact")
    tampered = [dict(r) for r in rows]
    tampered[i]["human_action"] = "interact"
    tampered[i].pop("digest")
    result = replay(practice, 6, tampered, stop_at_first_mismatch=False)
    assert result.mismatches[0].what == "human_action" and result.mismatches[0].tick == i


def test_horizon_ends_the_trial(practice: Kitchen) -> None:
    runner = TrialRunner(practice, seed=1, max_ticks=7)
    rows = _play(runner, make_policy("greedy", practice))
    assert len(rows) == 7 and runner.end_reason == "horizon"
    with pytest.raises(RuntimeError):
        runner.advance(runner.human_move(), runner.robot_move(None))


def test_interrupt_cancels_the_subtask_and_is_one_input_per_tick(practice: Kitchen) -> None:
    runner = TrialRunner(practice, seed=2, max_ticks=50)
    runner.pick("pickup_meat")
    runner.interrupt("left")
    runner.interrupt("down")  # replaces the unused "left": no backlog
    assert runner.subtask is None
    move = runner.human_move()
    assert move.action == Action.DOWN and move.interrupt and move.subtask is None
    assert move.picked == "pickup_meat"
    row = runner.advance(move, runner.robot_move(None))
    assert row["interrupt"] and row["human_action"] == "down" and row["human_subtask"] is None
    # The next tick has no input left: the human stays.
    nxt = runner.human_move()
    assert nxt.action == Action.STAY and not nxt.interrupt


def test_a_new_subtask_picked_while_one_is_unfinished_is_an_interrupt(practice: Kitchen) -> None:
    runner = TrialRunner(practice, seed=4, max_ticks=50)
    runner.pick("pickup_meat")
    first = runner.advance(runner.human_move(), runner.robot_move(None))
    assert not first["interrupt"] and first["human_subtask"] == "pickup_meat" and runner.subtask == "pickup_meat"
    runner.pick("pickup_meat")  # the same one again: no change of mind
    assert not runner.human_move().interrupt
    runner.pick("pickup_onion")
    row = runner.advance(runner.human_move(), runner.robot_move(None))
    assert row["interrupt"] and row["human_subtask"] == "pickup_onion" and row["subtask_picked"] == "pickup_onion"
    measures = trial_measures([first, row])
    assert measures["interruptions"] == 1 and measures["redundant_actions"] == int(first["human_action"] != "stay")


def test_bad_inputs_change_nothing(practice: Kitchen) -> None:
    runner = TrialRunner(practice, seed=2, max_ticks=50)
    runner.pick("pickup_onion")
    with pytest.raises(MessageError) as unknown:
        runner.pick("juggle")
    with pytest.raises(MessageError) as unavailable:
        runner.pick("deliver_dish")  # empty hands
    with pytest.raises(MessageError) as bad_action:
        runner.interrupt("fly")
    assert (unknown.value.code, unavailable.value.code, bad_action.value.code) == (
        "unknown_subtask",
        "subtask_unavailable",
        "unknown_action",
    )
    assert runner.subtask == "pickup_onion" and not runner.human_move().interrupt


def test_deadline_miss_falls_back_to_the_last_plan_and_keeps_memory(practice: Kitchen) -> None:
    runner = TrialRunner(practice, seed=4, max_ticks=100)
    policy = make_policy("greedy", practice)
    rows = _play(runner, policy, ticks=30, miss_every=3)
    misses = [r for r in rows if r["deadline_miss"]]
    assert misses and all(r["planner_ms"] is None for r in misses)
    # Greedy names its subtask, so a miss continues it (after the first answer).
    assert {r["fallback"] for r in misses} <= {"last_plan", "stay"}
    assert any(r["fallback"] == "last_plan" for r in misses)
    stale = DecisionResult(runner.state.tick - 1, Action.UP, "stale", {}, 0.0)
    move = runner.robot_move(stale)
    assert move.deadline_miss and runner.robot_memory != "stale"


def test_snapshot_resume_continues_bit_for_bit(practice: Kitchen) -> None:
    policy = make_policy("fov_aware", practice, {"n_rollouts": 2, "rollout_depth": 3})
    whole = TrialRunner(practice, seed=9, max_ticks=60)
    rows_whole = _play(whole, policy)
    first = TrialRunner(practice, seed=9, max_ticks=60)
    rows_a = _play(first, policy, ticks=25)
    snap = json.loads(json.dumps(first.snapshot()))
    resumed = TrialRunner(practice, seed=9, max_ticks=60)
    resumed.restore(snap)
    assert resumed.memory_restored and resumed.robot_memory == first.robot_memory
    rows_b = _play(resumed, policy)
    assert [r["digest"] for r in rows_a + rows_b] == [r["digest"] for r in rows_whole]


def test_from_rows_rebuilds_state_and_kb(practice: Kitchen) -> None:
    runner = TrialRunner(practice, seed=3, max_ticks=200)
    rows = _play(runner, make_policy("greedy", practice), ticks=50)
    rebuilt = TrialRunner.from_rows(practice, seed=3, max_ticks=200, rows=rows)
    assert rebuilt.state == runner.state and rebuilt.kb == runner.kb and rebuilt.subtask == runner.subtask
    assert not rebuilt.memory_restored
    broken = [dict(r) for r in rows]
    broken[10]["robot_action"] = "interact" if broken[10]["robot_action"] != "interact" else "stay"
    with pytest.raises(ValueError, match="do not replay"):
        TrialRunner.from_rows(practice, seed=3, max_ticks=200, rows=broken)
