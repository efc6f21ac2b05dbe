"""`epsilon` (epsilon): at each choice point (deviation.py) the greedy pick, or with probability
epsilon a subtask drawn uniformly from all those available to what the human holds (it may draw
the greedy one). A random errand is seen through like any deviation. epsilon = 0 is the greedy
human bit for bit."""

from __future__ import annotations

from typing import Any

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import HumanMind
from steakhouse.agents.humans.base import Param
from steakhouse.agents.humans.deviation import DeviatingHuman
from steakhouse.domain import subtasks
from steakhouse.domain.state import WorldState

PARAMS = {"epsilon": Param(float, 0.0, 1.0, 0.1, 0.0, "probability of a random subtask at a choice point")}


class EpsilonHuman(DeviatingHuman):
    def __init__(self, kitchen: Kitchen, epsilon: float, perfect_perception: bool = False) -> None:
        super().__init__(kitchen, perfect_perception)
        self.epsilon = epsilon

    def deviate(
        self,
        greedy_tier: tuple[str, ...],
        others: list[str],
        mind: HumanMind,
        state: WorldState,
        noise: np.random.Generator,
    ) -> str | None:
        if self.epsilon <= 0.0 or float(noise.random()) >= self.epsilon:
            return None
        choices = subtasks.available(state.human.holding)
        picked = choices[int(noise.integers(len(choices)))]
        return None if picked in greedy_tier else picked


def make(kitchen: Kitchen, params: dict[str, Any], perfect: bool) -> EpsilonHuman:
    return EpsilonHuman(kitchen, float(params["epsilon"]), perfect_perception=perfect)
