"""The pilot server's simulated clock (server/game/sim_clock.py): its parts, and that no setting
can switch it on for a real study."""

from __future__ import annotations

import asyncio
import math

import pytest
from steakhouse.server.game.messages import MessageError, PingMessage, parse_client_message
from steakhouse.server.game.sim_clock import (
    ReplyGate,
    SimulatedClock,
    SimulatedClockRefused,
    TickedRunClock,
    check_database,
)
from steakhouse.server.settings import Settings


def test_trial_seeds_are_a_function_of_pilot_seed_participant_and_position() -> None:
    clock = SimulatedClock(3)
    seed = clock.trial_seed("PROLIFIC_PID:pilot-3-0", 1)
    assert seed == SimulatedClock(3).trial_seed("PROLIFIC_PID:pilot-3-0", 1)
    others = {
        clock.trial_seed("PROLIFIC_PID:pilot-3-0", 2),
        clock.trial_seed("PROLIFIC_PID:pilot-3-1", 1),
        SimulatedClock(4).trial_seed("PROLIFIC_PID:pilot-3-0", 1),
    }
    assert seed not in others and len(others) == 3
    assert 0 <= seed < 2**63
    with pytest.raises(ValueError, match="non-negative"):
        SimulatedClock(-1)


def test_running_time_is_one_period_per_tick_whatever_the_wall_clock_does() -> None:
    clock = SimulatedClock(0).run_clock(4.0, elapsed_s=1.0)
    assert isinstance(clock, TickedRunClock)
    clock.start(1e9)
    for _ in range(4):
        clock.advance()
    clock.stop(5e9)
    assert clock.read(7e9) == pytest.approx(2.0)


def test_the_clock_refuses_any_database_but_sqlite() -> None:
    check_database("sqlite:////tmp/pilot/steakhouse.db")
    with pytest.raises(SimulatedClockRefused):
        check_database("postgresql+psycopg://u:p@127.0.0.1:5432/study")


def test_no_setting_switches_the_simulated_clock_on() -> None:
    # Only code that builds the app state itself (bots/pilot.py) can pass a clock: a setting
    # would be an environment variable away for a real study.
    assert not [name for name in Settings.model_fields if "sim" in name or "clock" in name or "pilot" in name]


def test_a_ping_may_carry_the_tick_it_acknowledges() -> None:
    message = parse_client_message('{"type": "ping", "tick": 12}')
    assert isinstance(message, PingMessage) and message.tick == 12
    assert parse_client_message('{"type": "ping"}') == PingMessage(type="ping")
    with pytest.raises(MessageError) as refused:
        parse_client_message('{"type": "ping", "tick": -1}')
    assert refused.value.code == "invalid_message"


def test_the_reply_gate_waits_for_the_acknowledgement() -> None:
    async def scenario() -> list[str]:
        gate, seen = ReplyGate(), []

        async def tick_loop() -> None:
            await gate.wait_for(2, "t_x")
            seen.append("tick")

        task = asyncio.create_task(tick_loop())
        await asyncio.sleep(0)
        gate.note(1)  # an older frame: not enough
        await asyncio.sleep(0)
        seen.append("after 1")
        gate.note(2)
        await asyncio.wait_for(task, 10)
        await gate.wait_for(0, "t_x")  # already acknowledged: returns at once
        return seen

    assert asyncio.run(scenario()) == ["after 1", "tick"]


def test_no_deadline_means_no_time_budget_for_the_planner() -> None:
    """A decision on the simulated clock (an infinite deadline) ignores the study's budget: it is
    the decision `simulate` and `power` make, with no wall-clock budget at all."""
    from steakhouse.domain.seeding import make_rng
    from steakhouse.server.game.planner_pool import PolicySpec, _policy, build_kitchen, decide
    from steakhouse.server.game.trial_runner import TrialRunner

    spec = PolicySpec.of(
        layout="island_1",
        layouts_dir=None,
        fov_degrees=120,
        kb_delay=3,
        planner="fov_aware",
        params={"n_rollouts": 2, "rollout_depth": 4, "budget_ms": 0.001},
    )
    runner = TrialRunner(build_kitchen(spec), seed=11, max_ticks=50)
    request = runner.decision_request()
    policy = _policy(spec)
    unbudgeted = policy.decide(
        request.state, policy.initial_memory(request.state), request.events, make_rng(11, "robot", 0), None
    )
    answer = decide(spec, request, 1e-6, math.inf)
    assert answer is not None
    assert answer.action == unbudgeted.action and answer.info.get("rounds") == unbudgeted.info.get("rounds")
    assert not answer.info.get("budget_hit", False)
