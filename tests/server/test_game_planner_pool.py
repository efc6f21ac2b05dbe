"""The planner worker pool: same answers as in-process, deadlines, bad configs, dead workers."""

from __future__ import annotations

import asyncio
import os
import signal
import time

import pytest
from steakhouse.agents.registry import make_policy
from steakhouse.domain.rules import step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import Action, initial_state
from steakhouse.server.game.planner_pool import (
    WORKER_NICE,
    PlannerConfigError,
    PlannerError,
    PlannerPool,
    PolicySpec,
    build_kitchen,
)
from steakhouse.server.game.trial_runner import DecisionRequest

GREEDY = PolicySpec.of(layout="practice", layouts_dir=None, fov_degrees=120, kb_delay=3, planner="greedy", params={})
SLOW = PolicySpec.of(
    layout="island_1",
    layouts_dir=None,
    fov_degrees=120,
    kb_delay=3,
    planner="fov_aware",
    params={"n_rollouts": 256, "rollout_depth": 32, "budget_ms": 5000},
)
BAD = PolicySpec.of(
    layout="practice", layouts_dir=None, fov_degrees=120, kb_delay=3, planner="greedy", params={"speed": 3}
)


def _far() -> float:
    return time.monotonic() + 30.0


def test_decisions_match_the_policy_run_in_process() -> None:
    kitchen = build_kitchen(GREEDY)
    policy = make_policy("greedy", kitchen)

    async def go() -> None:
        pool = PlannerPool(workers=2, warm=(GREEDY, BAD))
        try:
            await pool.ready()
            assert set(pool.problems()) == {BAD}
            with pytest.raises(PlannerConfigError, match="takes no parameters"):
                await pool.prepare(BAD)
            await pool.prepare(GREEDY)
            state, memory, events, fresh = initial_state(kitchen.layout), None, (), True
            for tick in range(40):
                request = DecisionRequest(tick, state, memory, fresh, events, 7)
                answer = await pool.submit(GREEDY, request, None, _far())
                mine = policy.decide(
                    state, policy.initial_memory(state) if fresh else memory, events, make_rng(7, "robot", tick)
                )
                assert answer is not None and (answer.action, answer.memory) == (mine.action, mine.memory)
                memory, fresh = answer.memory, False
                state, events = step(kitchen.layout, state, (Action.STAY, answer.action))
        finally:
            await pool.shutdown()

    asyncio.run(go())


def test_a_request_past_its_deadline_is_answered_none_and_cancelled_ones_are_skipped() -> None:
    kitchen = build_kitchen(GREEDY)
    request = DecisionRequest(0, initial_state(kitchen.layout), None, True, (), 1)

    async def go() -> None:
        pool = PlannerPool(workers=1)
        try:
            await pool.ready()
            assert await pool.submit(GREEDY, request, None, time.monotonic() - 1) is None
            dropped = pool.submit(GREEDY, request, None, _far())
            dropped.cancel()
            assert (await pool.submit(GREEDY, request, None, _far())) is not None
        finally:
            await pool.shutdown()

    asyncio.run(go())


def test_a_dead_worker_fails_its_decision_and_is_replaced() -> None:
    kitchen = build_kitchen(SLOW)
    request = DecisionRequest(0, initial_state(kitchen.layout), None, True, (), 1)
    quick = DecisionRequest(0, initial_state(build_kitchen(GREEDY).layout), None, True, (), 1)

    async def go() -> None:
        pool = PlannerPool(workers=1, warm=(SLOW, GREEDY))
        try:
            await pool.ready()
            slow = pool.submit(SLOW, request, 5.0, _far())
            await asyncio.sleep(0.5)  # it is thinking now
            os.kill(pool._pool[0].process.pid, signal.SIGKILL)
            with pytest.raises(PlannerError, match="died"):
                await asyncio.wait_for(slow, 10)
            assert pool.restarts == 1
            assert (await asyncio.wait_for(pool.submit(GREEDY, quick, None, _far()), 30)) is not None
        finally:
            await pool.shutdown()

    asyncio.run(go())


def test_a_planner_that_raises_fails_only_that_decision() -> None:
    unknown = PolicySpec.of(
        layout="practice", layouts_dir=None, fov_degrees=120, kb_delay=3, planner="no_such_planner", params={}
    )
    kitchen = build_kitchen(GREEDY)
    request = DecisionRequest(0, initial_state(kitchen.layout), None, True, (), 1)

    async def go() -> None:
        pool = PlannerPool(workers=1)
        try:
            await pool.ready()
            with pytest.raises(PlannerError, match="unknown planner"):
                await pool.submit(unknown, request, None, _far())
            assert (await pool.submit(GREEDY, request, None, _far())) is not None
            assert pool.restarts == 0
        finally:
            await pool.shutdown()

    asyncio.run(go())


def test_workers_run_below_the_server_s_cpu_priority() -> None:
    """So a decision in progress never holds the core the tick loop wakes up for."""

    async def go() -> None:
        pool = PlannerPool(workers=2)
        try:
            await pool.ready()
            mine = os.getpriority(os.PRIO_PROCESS, 0)
            for worker in pool._pool:
                assert worker.process.pid is not None
                assert os.getpriority(os.PRIO_PROCESS, worker.process.pid) == min(19, mine + WORKER_NICE)
        finally:
            await pool.shutdown()

    asyncio.run(go())
