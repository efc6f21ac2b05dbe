"""SuperSuit's route to train both agents with SB3-style libraries: the parallel env as a vector
env, concatenated over 2 worker processes (each gets the env by cloudpickle)."""

from __future__ import annotations

import numpy as np
import supersuit as ss
from steakhouse.envs import parallel_env


def test_concat_vec_envs_with_two_processes_runs() -> None:
    vec = ss.pettingzoo_env_to_vec_env_v1(parallel_env(layout="practice", horizon=30))
    envs = ss.concat_vec_envs_v1(vec, 2, num_cpus=2, base_class="gymnasium")
    try:
        envs.reset(seed=0)
        n = envs.num_envs
        assert n == 4  # 2 copies x 2 agents
        rng = np.random.default_rng(0)
        ends = 0
        for _ in range(35):
            _, rewards, terminated, truncated, _ = envs.step(rng.integers(6, size=n))
            ends += int(np.sum(truncated | terminated))
            assert len(rewards) == n
        assert ends >= n  # every copy reached the horizon once and was reset
    finally:
        envs.close()
