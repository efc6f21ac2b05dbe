"""What an agent of the environments observes: fixed-shape arrays, the same shape on every layout.

One observation is a dict of three float32 arrays, all in [0, 1]:

`grid`, shape (PLANES, GRID_HEIGHT, GRID_WIDTH) = (24, 11, 15) by default: the kitchen in the
top-left corner, padded with zeros to a grid that holds every shipped and generated kitchen
(the `grid_size` option sets another), one plane per feature (PLANE_NAMES gives the order):
  0     real: 1 on the layout's own tiles, 0 on the padding;
  1-8   the kitchen itself: counter, chopping board, plate / meat / onion dispenser, grill,
        serving counter, sink (static: the human knows its kitchen even where it does not look);
  9     the human's field of view (1 on the tiles the human sees now);
  10    this agent's position; 11 the partner's position;
  12-17 objects on counters: meat, onion, dirty plate, clean plate, steak on a plate, dish;
  18-23 grills, boards and sinks: occupied, and progress (ticks cooked / cook time, chops /
        chop time, rinses / wash time; 1 = done).
`agents`, shape (2, 12): row 0 this agent, row 1 the partner: [present, facing up/down/left/
  right (one-hot), holding nothing/meat/onion/dirty plate/clean plate/steak plate/dish].
`progress`, shape (2,): [tick / horizon, dishes delivered / orders].

With `flatten=True` the three are one float32 vector (grid, then agents, then progress, each
in C order; `flat_size` gives its length).

The human's observation is masked by its FOV: planes 11-23 and the partner's row are zero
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
    "real",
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
_REAL, _STATIC, _VIEW, _SELF, _PARTNER, _OBJECTS = 0, 1, 9, 10, 11, 12
_STATIONS = ((tiles.GRILL, 18), (tiles.BOARD, 20), (tiles.SINK, 22))
# The largest kitchen: the shipped layouts are at most 11 x 15 and domain/kitchen_gen.py draws
# widths 9-15 and heights 7-11.
GRID_SIZE: Final = (11, 15)  # (height, width)


def check_grid_size(grid_size: tuple[int, int], layout: Layout) -> tuple[int, int]:
    """`grid_size` as (height, width) if `layout` fits in it, else a clear error."""
    try:
        h, w = (int(v) for v in grid_size)
    except (TypeError, ValueError):
        raise ValueError(f"grid_size must be (height, width), got {grid_size!r}") from None
    if layout.height > h or layout.width > w:
        raise ValueError(
            f"layout {layout.name!r} is {layout.height} x {layout.width}, larger than the observation grid "
            f"{h} x {w}: pass grid_size=({max(h, layout.height)}, {max(w, layout.width)})"
        )
    return h, w


def flat_size(grid_size: tuple[int, int] = GRID_SIZE) -> int:
    return PLANES * grid_size[0] * grid_size[1] + 2 * AGENT_FEATURES + 2


def observation_space(grid_size: tuple[int, int] = GRID_SIZE, *, flatten: bool = False) -> spaces.Space:
    if flatten:
        return spaces.Box(0.0, 1.0, (flat_size(grid_size),), np.float32)
    return spaces.Dict(
        {
            "grid": spaces.Box(0.0, 1.0, (PLANES, *grid_size), np.float32),
            "agents": spaces.Box(0.0, 1.0, (2, AGENT_FEATURES), np.float32),
            "progress": spaces.Box(0.0, 1.0, (2,), np.float32),
        }
    )


def flatten_observation(obs: dict[str, np.ndarray]) -> np.ndarray:
    return np.concatenate([obs["grid"].ravel(), obs["agents"].ravel(), obs["progress"]])


class ObservationEncoder:
    """Encodes world states of one kitchen for either agent (static planes built once)."""

    def __init__(self, layout: Layout, fov: FovTable, horizon: int, grid_size: tuple[int, int] = GRID_SIZE) -> None:
        self.layout, self.fov, self.horizon = layout, fov, horizon
        self.grid_size = check_grid_size(grid_size, layout)
        self._static = np.zeros((PLANES, *self.grid_size), np.float32)
        self._static[_REAL, : layout.height, : layout.width] = 1.0
        for plane, ch in enumerate(STATIC_TILES, start=_STATIC):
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
        h, w = self.layout.height, self.layout.width
        view = np.zeros(self.grid_size, bool)
        view[:h, :w] = self.fov.view(human.pos, human.facing)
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
