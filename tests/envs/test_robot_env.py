"""The Gymnasium environment: Gymnasium's checker, registration, seeding, and that its ticks are
the engine's (the same episode as `steakhouse simulate` when the robot plays the greedy policy)."""

from __future__ import annotations

import hashlib
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from steakhouse.agents.registry import make_policy
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import state_digest
from steakhouse.envs import ENV_ID, RobotEnv
from steakhouse.sim.episode import run_episode


def test_gymnasium_check_env_passes_without_warnings() -> None:
    env = gymnasium.make(ENV_ID, layout="island_1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_registered_on_import_with_options() -> None:
    env = gymnasium.make(ENV_ID, layout="practice", horizon=7)
    assert isinstance(env.unwrapped, RobotEnv)
    env.reset(seed=0)
    for _ in range(7):
        _, _, terminated, truncated, info = env.step(4)
    assert (terminated, truncated, info["tick"]) == (False, True, 7)


def _run(env: RobotEnv, seed: int | None, actions: list[int]) -> list[tuple]:
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return out


def _same(a: list[tuple], b: list[tuple]) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict) and all(isinstance(w, np.ndarray) for w in u.values()):
                if not all(np.array_equal(u[k], v[k]) for k in u):
                    return False
            elif isinstance(u, dict):
                if u.keys() != v.keys() or not all(np.array_equal(u[k], v[k]) for k in u):
                    return False
            elif u != v:
                return False
    return True


def test_a_seed_fixes_the_episode_and_unseeded_resets_follow_from_it() -> None:
    actions = [int(a) for a in np.random.default_rng(0).integers(6, size=300)]
    one, two = RobotEnv(layout="island_1"), RobotEnv(layout="island_1")
    assert _same(_run(one, 11, actions), _run(two, 11, actions))
    assert _same(_run(one, None, actions), _run(two, None, actions))  # the next seed is drawn alike
    assert one.episode_seed == two.episode_seed != 11
    seeds = set()
    for seed in range(8):
        episode = _run(RobotEnv(layout="island_1"), seed, actions)
        seeds.add(tuple(step[-1]["human_action"] for step in episode[1:]))
    assert len(seeds) > 1  # the seed reaches the simulated human's tie-breaks


@pytest.mark.parametrize("layout", ["island_1", "practice"])
def test_the_robot_env_runs_the_engines_episode(layout: str) -> None:
    """With the greedy policy acting as the robot, the env plays the same episode as the
    simulator (sim/episode.py): same length, same end, every state, the same interruptions."""
    seed = 3
    env = RobotEnv(layout=layout, reward="dishes")
    k = env._kitchen
    robot = make_policy("greedy", k, {})
    env.reset(seed=seed)
    state = env._episode.state
    memory, events = robot.initial_memory(state), ()
    served, digest, interrupts = 0.0, hashlib.sha256(), 0
    while True:
        decision = robot.decide(state, memory, events, make_rng(seed, "robot", state.tick), None)
        memory = decision.memory
        _, reward, terminated, truncated, info = env.step(int(decision.action))
        served += reward
        interrupts += info["interrupt"]
        state, events = env._episode.state, env._episode.events
        digest.update(state_digest(state).encode())
        if terminated or truncated:
            break
    reference = run_episode(k, make_policy("greedy", k, {}), seed)
    assert (state.tick, terminated) == (reference.timesteps, reference.completed)
    assert digest.hexdigest() == reference.digest  # every state of the episode
    assert served == state.delivered == k.layout.orders
    assert interrupts == reference.interruptions


def test_bad_input_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="render_mode"):
        RobotEnv(render_mode="human")
    with pytest.raises(ValueError, match="no parameter"):
        RobotEnv(human="epsilon", human_params={"epsilonn": 0.1})
    with pytest.raises(Exception, match="nowhere"):
        RobotEnv(layout="nowhere")
    env = RobotEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="0-5"):
        env.step(6)
    with pytest.raises(ValueError, match="0-5"):
        env.step("left")
    with pytest.raises(ValueError, match="non-negative"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"layuot": "practice"})
    with pytest.raises(KeyError, match="unknown layout"):
        env.reset(seed=0, options={"layout": "nowhere"})
