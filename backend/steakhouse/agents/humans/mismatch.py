"""`mismatch` (fov_degrees, kb_delay): the greedy human whose perception is not what the robot
models. It sees through its own FOV cone and acknowledges a status after its own delay, while the
robot's kitchen (its planner, belief and rollouts) keeps the modelled values (120 degrees and 3
ticks unless the run says otherwise). The episode measures the KB gap, the FOV and the robot's
visibility on this human's own perception, since those are facts about the person. Values equal
to the modelled ones give the very same kitchen, hence the greedy human bit for bit.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.human_model import GreedyHuman
from steakhouse.agents.humans.base import Param

PARAMS = {
    "fov_degrees": Param(float, 1.0, 360.0, 90.0, None, "the human's FOV in degrees (the robot's model: its own)"),
    "kb_delay": Param(int, 1, 1000, None, None, "the human's KB delay in ticks (default: the robot's model's)"),
}


def perceived_kitchen(modelled: Kitchen, fov_degrees: float | None, kb_delay: int | None) -> Kitchen:
    """The kitchen as this human perceives it: the modelled one with its FOV width and delay."""
    fov = modelled.fov if fov_degrees is None else replace(modelled.fov, degrees=float(fov_degrees))
    delay = modelled.kb_delay if kb_delay is None else int(kb_delay)
    if fov == modelled.fov and delay == modelled.kb_delay:
        return modelled
    return kitchen(modelled.layout, fov, delay)


def make(modelled: Kitchen, params: dict[str, Any], perfect: bool) -> GreedyHuman:
    own = perceived_kitchen(modelled, params.get("fov_degrees"), params.get("kb_delay"))
    return GreedyHuman(own, perfect_perception=perfect)
