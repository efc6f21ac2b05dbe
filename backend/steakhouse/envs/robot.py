"""The kitchen as a Gymnasium env for the robot, with the simulated human inside it."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from steakhouse.agents.human_model import GreedyHuman, HumanMind
from steakhouse.domain.layout import Layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ACTIONS, ROBOT
from steakhouse.envs.game import Episode, Options, parse_action
from steakhouse.envs.observation import ObservationEncoder, observation_space

Obs = dict[str, Any]  # the arrays of observation.py ("grid", "agents", "progress"), as spaces.Dict types it
_SEEDS = 2**32  # episode seeds drawn after the first reset(seed=...) lie in [0, 2**32)


class RobotEnv(gym.Env[Obs, np.int64]):
    """## Description

    The Steakhouse kitchen of the FOV-aware planning study seen from the robot. The agent is
    the robot; the human is the study's simulated human (agents/human_model.py: the greedy,
    myopic model acting on its own knowledge base, which it updates only from what its field of
    view shows, after the KB delay). Together they cook and serve steak dishes on one layout.
    Each step runs one tick of the engine's tick core with the robot's action and the simulated
    human's. Registered as `Steakhouse-v0` (`gymnasium.make("Steakhouse-v0", layout=...)`).

    ## Observation

    A `Dict` of float32 arrays in [0, 1] (steakhouse/envs/observation.py has the exact layout):
    `grid` (23, height, width) feature planes of the whole kitchen, the human's current FOV
    among them (plane 8); `agents` (2, 12), the robot then the human (facing, what each
    holds); `progress` (2,), time and dishes. The human's KB is hidden (the robot must infer
    what the human knows), but `info` reports it for analysis: `kb_gap`, `robot_in_view`, the
    human's action and subtask, and `interrupt` (the human abandoned its subtask at this tick).

    ## Actions

    `Discrete(6)`: 0 up, 1 down, 2 left, 3 right, 4 stay, 5 interact.

    ## Rewards

    Team reward: +1 for every dish served at this tick (by either agent), minus `step_cost`
    (default 0) every tick.

    ## Episode end

    Terminated when all of the layout's orders are served; truncated at `horizon` ticks (the
    layout's own horizon by default).

    ## Arguments

    `layout` (a name from layouts/, a path, or a Layout), `horizon`, `fov_degrees`,
    `fov_range`, `occlusion`, `kb_delay`, `step_cost`, `perfect_human` (the human sees
    everything: the study's baseline model), `layouts_dir`.

    ## Seeding

    `reset(seed=s)` makes the episode's seed `s`: the simulated human's random tie-breaks at
    tick t come from `make_rng(s, "human", t)` (domain/seeding.py), as in `steakhouse
    simulate`. A reset without a seed draws the next episode's seed from the env's seeded
    generator, so a sequence of episodes is reproducible from the first seed.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (as Gymnasium declares it)

    def __init__(
        self,
        layout: str | Layout = "island_1",
        *,
        perfect_human: bool = False,
        render_mode: None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (none is)")
        self.options = Options.make(layout, **options)
        self._kitchen = self.options.kitchen()
        self._human = GreedyHuman(self._kitchen, perfect_perception=perfect_human)
        self._perfect = perfect_human
        self._encoder = ObservationEncoder(self.options.layout, self._kitchen.knowledge.fov, self.options.horizon)
        self.observation_space = observation_space(self.options.layout)
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.render_mode = None
        self._episode: Episode | None = None
        self._mind: HumanMind | None = None
        self.episode_seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Obs, dict[str, Any]]:
        if seed is not None and seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        super().reset(seed=seed)
        self.episode_seed = seed if seed is not None else int(self.np_random.integers(_SEEDS))
        episode = Episode(self._kitchen, self.options.horizon, perfect_human=self._perfect)
        self._episode, self._mind = episode, self._human.initial(episode.state)
        info = episode.info(None) | {"seed": self.episode_seed, "human_subtask": None, "interrupt": False}
        return self._encoder.encode(episode.state, ROBOT), info

    def step(self, action: Any) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        episode, mind = self._episode, self._mind
        if episode is None or mind is None or self.episode_seed is None:
            raise RuntimeError("call reset() before step()")
        if episode.terminated or episode.truncated:
            raise RuntimeError("the episode is over: call reset()")
        robot = parse_action(action, "robot")
        before = episode.state
        human, mind = self._human.act(mind, before, make_rng(self.episode_seed, "human", before.tick))
        tick = episode.advance(human, robot, human_subtask=mind.subtask, interrupt=mind.interrupted)
        self._mind = replace(mind, kb=tick.kb)
        info = episode.info(tick) | {
            "human_action": human.label,
            "human_subtask": mind.subtask,
            "interrupt": tick.interrupt,
        }
        obs = self._encoder.encode(episode.state, ROBOT)
        return obs, episode.reward(before, self.options.step_cost), episode.terminated, episode.truncated, info
