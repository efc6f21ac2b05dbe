"""`boltzmann` (tau): at each choice point (deviation.py) the human picks subtask s with
probability ∝ exp(value(s) / tau), a softmax over the greedy rule's own preferences.

value(s) is the greedy rule's ranking in units of one tier, from the human's KB: 0 for the rule's
best tier (the subtasks greedy picks among), -1 for another subtask the KB says makes progress
(an ingredient for a station it believes empty, chopping or washing waiting on a board or sink, a
clean plate to take, a plate to fetch: the rule's lower tiers), -2 for one the KB says is
pointless now (a station it believes taken or empty of what the subtask needs, setting down what
it could carry on). Path cost is left out on purpose: the greedy rule ignores it, and a
softmax over it would not tend to the greedy human as tau -> 0.

Drawing the best tier leaves the choice among its members to the greedy tie-break, so as
tau -> 0 (exp(-1/tau) underflows to 0 below tau ~ 0.0014) the model *is* the greedy human, bit
for bit; tau = 1 takes a lower-tier subtask with weight e^-1 = 0.37 against each best one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import HumanMind
from steakhouse.agents.humans.base import Param
from steakhouse.agents.humans.deviation import DeviatingHuman
from steakhouse.domain.state import WorldState

PARAMS = {"tau": Param(float, 0.0, 100.0, 0.5, 0.0, "softmax temperature, in tiers of the greedy rule")}


class BoltzmannHuman(DeviatingHuman):
    def __init__(self, kitchen: Kitchen, tau: float, perfect_perception: bool = False) -> None:
        super().__init__(kitchen, perfect_perception)
        self.tau = tau
        kinds = [var.kind for var in kitchen.knowledge.vars]
        self._kinds = kinds

    def value(self, name: str, mind: HumanMind, state: WorldState) -> int:
        """-1 if the KB says `name` makes progress, -2 if pointless (for a subtask outside the best tier)."""
        if state.human.holding is not None:
            return -2  # the only other choice is setting down, or carrying where it cannot go
        status: dict[str, list[str]] = {"grill": [], "board": [], "sink": []}
        for kind, value in zip(self._kinds, mind.kb.values, strict=True):
            if kind in status:
                status[kind].append(value)
        useful = {
            "pickup_meat": "empty" in status["grill"],
            "pickup_onion": "empty" in status["board"],
            "pickup_plate": True,  # the rule's fallback: a plate is always needed
            "chop_onion": any(v.startswith("onion") for v in status["board"]),
            "wash_plate": any(v.startswith("dirty") for v in status["sink"]),
            "pickup_clean_plate": "clean" in status["sink"],
        }
        return -1 if useful.get(name, False) else -2

    def deviate(
        self,
        greedy_tier: tuple[str, ...],
        others: list[str],
        mind: HumanMind,
        state: WorldState,
        noise: np.random.Generator,
    ) -> str | None:
        if self.tau <= 0.0:
            return None
        weights = np.array([math.exp(self.value(s, mind, state) / self.tau) for s in others])
        best = float(len(greedy_tier))  # each best-tier subtask weighs exp(0) = 1
        total = best + float(weights.sum())
        u = float(noise.random()) * total
        if u < best or weights.sum() == 0.0:
            return None
        cumulative = best + np.cumsum(weights)
        return others[min(int(np.searchsorted(cumulative, u, side="right")), len(others) - 1)]


def make(kitchen: Kitchen, params: dict[str, Any], perfect: bool) -> BoltzmannHuman:
    return BoltzmannHuman(kitchen, float(params["tau"]), perfect_perception=perfect)
