"""`slow` (k): the greedy human who acts only every k-th tick (tick % k == 0) and stands still in
between: its reactions and its walking are k times slower than the robot's. It keeps perceiving
every tick (its KB follows the world as ever) and keeps pursuing its subtask while it waits.
k = 1 is the greedy human bit for bit."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import GreedyHuman, HumanMind
from steakhouse.agents.humans.base import Param
from steakhouse.domain.state import Action, WorldState

PARAMS = {"k": Param(int, 1, 100, 2, 1, "the human acts every k-th tick")}


class SlowHuman:
    def __init__(self, kitchen: Kitchen, k: int, perfect_perception: bool = False) -> None:
        self.greedy = GreedyHuman(kitchen, perfect_perception=perfect_perception)
        self.kitchen = kitchen
        self.perfect = perfect_perception
        self.k = k

    def initial(self, state: WorldState) -> HumanMind:
        return self.greedy.initial(state)

    def act(self, mind: HumanMind, state: WorldState, rng: np.random.Generator) -> tuple[Action, HumanMind]:
        if state.tick % self.k:
            # Waiting is no change of mind: what it held and did last stay as they were, so the
            # subtask's end is still judged on its own last step.
            return Action.STAY, replace(mind, interrupted=False)
        return self.greedy.act(mind, state, rng)


def make(kitchen: Kitchen, params: dict[str, Any], perfect: bool) -> SlowHuman:
    return SlowHuman(kitchen, int(params["k"]), perfect_perception=perfect)
