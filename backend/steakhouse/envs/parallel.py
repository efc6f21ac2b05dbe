"""The kitchen as a PettingZoo ParallelEnv: the human and the robot act at once."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from steakhouse.domain.layout import Layout
from steakhouse.domain.state import ACTIONS, HUMAN, ROBOT
from steakhouse.envs.game import AGENTS, Episode, Options, parse_action
from steakhouse.envs.observation import ObservationEncoder, observation_space

Obs = dict[str, np.ndarray]


class SteakhouseParallelEnv(ParallelEnv[str, Obs, int]):
    """## Description

    The Steakhouse kitchen of the FOV-aware planning study: two agents, `"human"` and `"robot"`,
    cook and serve steak dishes (meat grilled, onion chopped to garnish, plate washed, steak
    plated, garnish added, dish served) on one layout. Both act at every tick; the engine's
    rules resolve the joint action (sim/tick.py, the tick core the studies also run on). The
    human's knowledge base (what it has acknowledged seeing, with the KB delay) is tracked as in
    the study and reported in `infos`.

    ## Observation

    A `Dict` of float32 arrays in [0, 1] (steakhouse/envs/observation.py has the exact layout):
    `grid` (23, height, width) feature planes, `agents` (2, 12) for this agent and the partner,
    `progress` (2,) time and dishes. The human's observation is masked by its field of view: it
    sees the kitchen's fixed layout, but objects, station contents and the robot only where its
    FOV reaches now. The robot sees everything, including the human's FOV (plane 8).

    ## Actions

    `Discrete(6)` per agent: 0 up, 1 down, 2 left, 3 right, 4 stay, 5 interact (the engine's
    `Action` order). Moving turns the agent; a blocked move only turns it.

    ## Rewards

    Shared: +1 for every dish served at this tick, minus `step_cost` (default 0) every tick.

    ## Episode end

    Terminated when all of the layout's orders are served; truncated at `horizon` ticks (the
    layout's own horizon by default). Both agents end together; `agents` is then empty.

    ## Arguments

    `layout` (a name from layouts/, a path, or a Layout), `horizon`, `fov_degrees`,
    `fov_range`, `occlusion`, `kb_delay`, `step_cost`, `layouts_dir`. Seeded by
    `reset(seed=...)`; the engine itself draws no random numbers, so equal actions give equal
    episodes.
    """

    metadata = {"name": "steakhouse_v0", "render_modes": [], "is_parallelizable": True}  # noqa: RUF012 (as PettingZoo declares it)

    def __init__(self, layout: str | Layout = "island_1", **options: Any) -> None:
        self.options = Options.make(layout, **options)
        self._kitchen = self.options.kitchen()
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.render_mode = None
        self._encoder = ObservationEncoder(self.options.layout, self._kitchen.knowledge.fov, self.options.horizon)
        self._obs_space = observation_space(self.options.layout)
        self._act_space = spaces.Discrete(len(ACTIONS))
        self._episode: Episode | None = None

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        self._check_agent(agent)
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space[Any]:
        self._check_agent(agent)
        return self._act_space

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Obs], dict]:
        if seed is not None and seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        self._episode = Episode(self._kitchen, self.options.horizon)
        self.agents = list(self.possible_agents)
        info = self._episode.info(None)
        return self._observations(), {agent: dict(info) for agent in self.agents}

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, Obs], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict]]:
        episode = self._episode
        if episode is None or not self.agents:
            raise RuntimeError("the episode is over (or never started): call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for {missing}; give one for each of {self.agents}")
        before = episode.state
        tick = episode.advance(parse_action(actions["human"], "human"), parse_action(actions["robot"], "robot"))
        reward = episode.reward(before, self.options.step_cost)
        terminated, truncated = episode.terminated, episode.truncated
        info = episode.info(tick)
        agents = self.agents
        obs = self._observations()
        if terminated or truncated:
            self.agents = []
        return (
            obs,
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, terminated),
            dict.fromkeys(agents, truncated),
            {agent: dict(info) for agent in agents},
        )

    def close(self) -> None:
        self._episode = None

    def _observations(self) -> dict[str, Obs]:
        assert self._episode is not None
        state = self._episode.state
        return {"human": self._encoder.encode(state, HUMAN), "robot": self._encoder.encode(state, ROBOT)}

    def _check_agent(self, agent: str) -> None:
        if agent not in AGENTS:
            raise KeyError(f"no agent {agent!r}; the agents are {list(AGENTS)}")


def parallel_env(layout: str | Layout = "island_1", **options: Any) -> SteakhouseParallelEnv:
    """The Steakhouse kitchen as a PettingZoo ParallelEnv (see SteakhouseParallelEnv)."""
    return SteakhouseParallelEnv(layout, **options)
