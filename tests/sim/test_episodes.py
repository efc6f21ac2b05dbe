"""Headless episodes: every simulation layout finishes, and a seed fixes the whole trajectory."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import available_layouts, resolve_layout, sim_set
from steakhouse.domain.state import WorldState, state_digest
from steakhouse.sim.checks import check_replay
from steakhouse.sim.episode import run_episode

SIM_SET = [lay.name for lay in sim_set()]
SEEDS = range(10)


def test_the_sim_set_is_six_layouts() -> None:
    assert len(SIM_SET) == 6


@pytest.mark.parametrize("name", sorted(available_layouts()))  # the sim set, practice, the study maps
def test_greedy_robot_and_simulated_human_finish_every_order(name: str) -> None:
    layout = resolve_layout(name)
    k = kitchen(layout)
    robot = make_policy("greedy", k, {})
    for seed in SEEDS:
        result = run_episode(k, robot, seed, record=True)
        assert result.completed, f"{name} seed {seed}: {result.timesteps} timesteps, not done"
        assert result.timesteps < layout.horizon
        assert result.trajectory is not None and len(result.trajectory) == result.timesteps
        final = check_replay(k, seed, result.trajectory, result.digest)
        # N orders means N deliveries, and the episode stops at the last one.
        assert final.delivered == layout.orders == final.orders and final.done
        assert WorldState.from_dict(result.trajectory[-1]["state"]) == final  # rows hold the state after
        assert not WorldState.from_dict(result.trajectory[-2]["state"]).done


def test_same_seed_same_trajectory_other_seed_another() -> None:
    k = kitchen(resolve_layout("island_2"))
    robot = make_policy("greedy", k, {})
    a, b, c = (run_episode(k, robot, s, record=True) for s in (4, 4, 5))
    assert a.digest == b.digest and a.trajectory == b.trajectory and a.summary()["timesteps"] == b.timesteps
    assert c.digest != a.digest


def test_digest_is_the_same_in_another_process_with_another_hash_seed() -> None:
    k = kitchen(resolve_layout("u_shaped_2"))
    here = run_episode(k, make_policy("greedy", k, {}), 7).digest
    script = (
        "from steakhouse.agents.context import kitchen\n"
        "from steakhouse.agents.registry import make_policy\n"
        "from steakhouse.domain.layout import resolve_layout\n"
        "from steakhouse.sim.episode import run_episode\n"
        "k = kitchen(resolve_layout('u_shaped_2'))\n"
        "print(run_episode(k, make_policy('greedy', k, {}), 7).digest)\n"
    )
    digests = set()
    for hash_seed in ("1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
        digests.add(out.stdout.strip())
    assert digests == {here}


def test_state_digest_ignores_dict_order_and_sees_every_field() -> None:
    k = kitchen(resolve_layout("practice"))
    result = run_episode(k, make_policy("greedy", k, {}), 0, record=True)
    assert result.trajectory is not None
    states = [WorldState.from_dict(r["state"]) for r in result.trajectory]
    digests = [state_digest(s) for s in states]
    assert len(set(digests)) == len(set(states))  # distinct states, distinct digests
    assert all(len(d) == 64 for d in digests)


def test_horizon_cuts_an_episode_short() -> None:
    k = kitchen(resolve_layout("island_1"))
    result = run_episode(k, make_policy("greedy", k, {}), 0, horizon=30)
    assert result.timesteps == 30 and not result.completed


def test_decision_timing_uses_the_injected_clock_only() -> None:
    k = kitchen(resolve_layout("practice"))
    ticks = iter(range(10_000))
    result = run_episode(k, make_policy("greedy", k, {}), 0, clock=lambda: float(next(ticks)))
    # Each decision reads the fake clock twice, one "second" apart.
    assert result.decision_ms and set(result.decision_ms) == {1000.0}
    untimed = run_episode(k, make_policy("greedy", k, {}), 0)
    assert untimed.decision_ms == [] and untimed.digest == result.digest
