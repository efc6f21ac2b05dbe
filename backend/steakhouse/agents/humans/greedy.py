"""`greedy`: the simulated human of the original study (agents/human_model.GreedyHuman), the
default everywhere and the reference every other model is measured against."""

from __future__ import annotations

from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import GreedyHuman
from steakhouse.agents.humans.base import Param

PARAMS: dict[str, Param] = {}


def make(kitchen: Kitchen, params: dict[str, Any], perfect: bool) -> GreedyHuman:
    return GreedyHuman(kitchen, perfect_perception=perfect)
