"""The engine as environments for people who train agents.

    import steakhouse.envs
    env = steakhouse.envs.parallel_env(layout="island_1")   # PettingZoo ParallelEnv, "human" + "robot"
    env = steakhouse.envs.RobotEnv(layout="island_1")       # Gymnasium env: the robot acts
    env = gymnasium.make("Steakhouse-v0", layout="island_1")  # the same, registered on import

Both are thin adapters over the engine's tick core (the same ticks the studies and
`steakhouse simulate` run); see their docstrings for observations, actions, rewards and the
episode's end.
"""

from __future__ import annotations

import gymnasium

from steakhouse.domain.layout import DEFAULTS
from steakhouse.envs.parallel import SteakhouseParallelEnv, parallel_env
from steakhouse.envs.robot import RobotEnv

ENV_ID = "Steakhouse-v0"

# The layouts' own horizon (DEFAULTS["horizon"]): the env truncates there itself; a longer
# `horizon` needs gymnasium.make(..., max_episode_steps=...) too.
MAX_EPISODE_STEPS = DEFAULTS["horizon"]

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="steakhouse.envs.robot:RobotEnv", max_episode_steps=MAX_EPISODE_STEPS)

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "RobotEnv", "SteakhouseParallelEnv", "parallel_env"]
