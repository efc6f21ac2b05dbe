"""What an agent of the environments observes: fixed-shape arrays for one kitchen.

One observation is a dict of three float32 arrays, all in [0, 1]:

`grid`, shape (PLANES, height, width), one plane per feature (PLANE_NAMES gives the order):
  0-7   the kitchen itself: counter, chopping board, plate / meat / onion dispenser, grill,
        serving counter, sink (static: the human knows its kitchen even where it does not look);
  8     the human's field of view (1 on the tiles the human sees now);
  9     this agent's position; 10 the partner's position;
  11-16 objects on counters: meat, onion, dirty plate, clean plate, steak on a plate, dish;
  17-22 grills, boards and sinks: occupied, and progress (ticks cooked / cook time, chops /
        chop time, rinses / wash time; 1 = done).
`agents`, shape (2, 12): row 0 this agent, row 1 the partner: [present, facing up/down/left/
  right (one-hot), holding nothing/meat/onion/dirty plate/clean plate/steak plate/dish].
`progress`, shape (2,): [tick / horizon, dishes delivered / orders].

The human's observation is masked by its FOV: planes 10-22 and the partner's row are zero
outside what the human sees (the partner's row entirely when the robot is out of view). The
robot sees the whole kitchen (the robot of the study has full observability).
"""

from __future__ import annotations

from typing import Final

import numpy as np
from gymnasium import spaces

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout
from steakhouse.domain.state import FACING_INDEX, ROBOT, WorldState
from steakhouse.perception.fov import FovTable

STATIC_TILES: Final = (tiles.COUNTER, *sorted(tiles.STATIONS))  # B D M O P S W: a fixed order
HELD: Final = (tiles.MEAT, tiles.ONION, tiles.DIRTY_PLATE, tiles.CLEAN_PLATE, tiles.STEAK_PLATE, tiles.DISH)
PLANE_NAMES: Final = (
    "counter",
    *(tiles.STATION_NAMES[ch].replace(" ", "_") for ch in STATIC_TILES[1:]),
    "human_view",
    "self",
    "partner",
    *(f"counter_{obj}" for obj in HELD),
    "grill_occupied",
    "grill_progress",
    "board_occupied",
    "board_progress",
    "sink_occupied",
    "sink_progress",
)
PLANES: Final = len(PLANE_NAMES)
AGENT_FEATURES: Final = 1 + 4 + 1 + len(HELD)
_VIEW, _SELF, _PARTNER, _OBJECTS = 8, 9, 10, 11
_STATIONS = ((tiles.GRILL, 17), (tiles.BOARD, 19), (tiles.SINK, 21))


def observation_space(layout: Layout) -> spaces.Dict:
    h, w = layout.height, layout.width
    return spaces.Dict(
        {
            "grid": spaces.Box(0.0, 1.0, (PLANES, h, w), np.float32),
            "agents": spaces.Box(0.0, 1.0, (2, AGENT_FEATURES), np.float32),
            "progress": spaces.Box(0.0, 1.0, (2,), np.float32),
        }
    )


class ObservationEncoder:
    """Encodes world states of one kitchen for either agent (static planes built once)."""

    def __init__(self, layout: Layout, fov: FovTable, horizon: int) -> None:
        self.layout, self.fov, self.horizon = layout, fov, horizon
        self._static = np.zeros((PLANES, layout.height, layout.width), np.float32)
        for plane, ch in enumerate(STATIC_TILES):
            for x, y in layout.positions(ch):
                self._static[plane, y, x] = 1.0
        totals = (layout.cook_time, layout.chop_time, layout.wash_time)
        self._stations = [
            (plane, layout.positions(ch), total) for (ch, plane), total in zip(_STATIONS, totals, strict=True)
        ]

    def encode(self, state: WorldState, agent: int) -> dict[str, np.ndarray]:
        """The observation of `agent` (HUMAN or ROBOT) at `state`."""
        grid = self._static.copy()
        human = state.human
        view = self.fov.view(human.pos, human.facing)
        grid[_VIEW] = view
        me, partner = state.agents[agent], state.agents[1 - agent]
        grid[_SELF, me.pos[1], me.pos[0]] = 1.0
        grid[_PARTNER, partner.pos[1], partner.pos[0]] = 1.0
        for (x, y), obj in state.counters:
            grid[_OBJECTS + HELD.index(obj), y, x] = 1.0
        for (plane, positions, total), values in zip(
            self._stations, (state.grills, state.boards, state.sinks), strict=True
        ):
            for (x, y), value in zip(positions, values, strict=True):
                if value is not None:
                    grid[plane, y, x] = 1.0
                    grid[plane + 1, y, x] = min(1.0, value / total)
        agents = np.zeros((2, AGENT_FEATURES), np.float32)
        agents[0] = _agent_row(me.facing, me.holding)
        partner_seen = agent == ROBOT or bool(view[partner.pos[1], partner.pos[0]])
        if partner_seen:
            agents[1] = _agent_row(partner.facing, partner.holding)
        if agent != ROBOT:
            grid[_PARTNER:] *= view  # the human sees nothing of the world outside its FOV
        progress = np.array([min(1.0, state.tick / self.horizon), state.delivered / max(1, state.orders)], np.float32)
        return {"grid": grid, "agents": agents, "progress": progress}


def _agent_row(facing: tuple[int, int], holding: str | None) -> np.ndarray:
    row = np.zeros(AGENT_FEATURES, np.float32)
    row[0] = 1.0
    row[1 + FACING_INDEX[facing]] = 1.0
    row[5 + (0 if holding is None else 1 + HELD.index(holding))] = 1.0
    return row
