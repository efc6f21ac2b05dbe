"""Which actions can do anything now, for action-masked training (MaskablePPO's
`action_masks()`, and `info["action_mask"]`).

An action is masked (0) when it would leave the kitchen as it is, the partner standing still:
a move toward a tile the agent cannot enter (a counter, a station, the partner) while already
facing it, and an interact that does nothing (facing the floor, a counter with nothing to put
down or pick up, a station that refuses what it is offered). Stay is never masked. The mask
only narrows what a policy explores: a masked action is still a legal action of step().
"""

from __future__ import annotations

import numpy as np

from steakhouse.domain.layout import Layout
from steakhouse.domain.rules import interact_outcome
from steakhouse.domain.state import ACTIONS, DIRECTIONS, Action, WorldState


def action_mask(layout: Layout, state: WorldState, who: int) -> np.ndarray:
    """An int8 array over the six actions (Action order): 1 = can do something now."""
    mask = np.ones(len(ACTIONS), np.int8)
    agent, partner = state.agents[who], state.agents[1 - who]
    for action, (dx, dy) in DIRECTIONS.items():
        target = (agent.pos[0] + dx, agent.pos[1] + dy)
        enterable = layout.walkable(target) and target != partner.pos
        if not enterable and agent.facing == (dx, dy):
            mask[action] = 0
    if interact_outcome(layout, state, who) == "bump":
        mask[Action.INTERACT] = 0
    return mask
