"""Pictures of a kitchen for `render()`: an RGB frame (render_mode "rgb_array", what
gymnasium's RecordVideo writes) and a text grid (render_mode "ansi").

Both show the whole kitchen, the two agents (facing and what they hold), objects on counters,
station contents, and the human's field of view: tinted in the frame; in the text the floor
it sees is '.', the floor it does not see blank.
"""

from __future__ import annotations

from typing import Final

import numpy as np

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout
from steakhouse.domain.state import HUMAN, ROBOT, WorldState

CELL: Final = 24  # pixels per tile

_TILE_RGB: Final = {
    tiles.FLOOR: (232, 224, 206),
    tiles.COUNTER: (150, 111, 74),
    tiles.ONION_DISPENSER: (214, 190, 96),
    tiles.MEAT_DISPENSER: (176, 64, 64),
    tiles.PLATE_DISPENSER: (170, 170, 180),
    tiles.SINK: (80, 140, 200),
    tiles.BOARD: (196, 160, 110),
    tiles.GRILL: (60, 60, 60),
    tiles.SERVING: (90, 170, 90),
}
_OBJECT_RGB: Final = {
    tiles.MEAT: (200, 40, 40),
    tiles.ONION: (240, 220, 120),
    tiles.DIRTY_PLATE: (130, 110, 90),
    tiles.CLEAN_PLATE: (250, 250, 250),
    tiles.STEAK_PLATE: (140, 60, 30),
    tiles.DISH: (40, 160, 60),
}
_AGENT_RGB: Final = {HUMAN: (40, 90, 220), ROBOT: (230, 120, 20)}
_FOV_TINT: Final = np.array((255, 240, 120), np.float32)

_TILE_CHAR: Final = {tiles.FLOOR: ".", tiles.HUMAN_START: ".", tiles.ROBOT_START: "."}
_OBJECT_CHAR: Final = {
    tiles.MEAT: "m",
    tiles.ONION: "o",
    tiles.DIRTY_PLATE: "d",
    tiles.CLEAN_PLATE: "c",
    tiles.STEAK_PLATE: "s",
    tiles.DISH: "*",
}
_ARROW: Final = {(0, -1): "^", (0, 1): "v", (-1, 0): "<", (1, 0): ">"}


def _station_contents(layout: Layout, state: WorldState) -> dict[tuple[int, int], tuple[str, float]]:
    """What grills, boards and sinks hold: (object drawn there, progress 0-1)."""
    out: dict[tuple[int, int], tuple[str, float]] = {}
    for ch, values, total, obj in (
        (tiles.GRILL, state.grills, layout.cook_time, tiles.MEAT),
        (tiles.BOARD, state.boards, layout.chop_time, tiles.ONION),
        (tiles.SINK, state.sinks, layout.wash_time, tiles.DIRTY_PLATE),
    ):
        for pos, value in zip(layout.positions(ch), values, strict=True):
            if value is not None:
                out[pos] = (obj, min(1.0, value / total))
    return out


def rgb_frame(layout: Layout, state: WorldState, view: np.ndarray, cell: int = CELL) -> np.ndarray:
    """An (height * cell, width * cell, 3) uint8 picture; `view` is the human's FOV mask (h, w)."""
    h, w = layout.height, layout.width
    frame = np.zeros((h * cell, w * cell, 3), np.float32)
    for y in range(h):
        for x in range(w):
            colour = np.array(_TILE_RGB.get(layout.tile((x, y)), _TILE_RGB[tiles.FLOOR]), np.float32)
            if view[y, x]:
                colour = 0.6 * colour + 0.4 * _FOV_TINT
            block = frame[y * cell : (y + 1) * cell, x * cell : (x + 1) * cell]
            block[:] = colour
            block[0, :] = block[:, 0] = colour * 0.8  # a grid line
    quarter = cell // 4
    for (x, y), obj in state.counters:
        frame[y * cell + quarter : (y + 1) * cell - quarter, x * cell + quarter : (x + 1) * cell - quarter] = (
            _OBJECT_RGB[obj]
        )
    for (x, y), (obj, progress) in _station_contents(layout, state).items():
        top = y * cell + quarter
        frame[top : top + 2 * quarter, x * cell + quarter : (x + 1) * cell - quarter] = _OBJECT_RGB[obj]
        bar = max(1, round(progress * (cell - 2)))
        frame[(y + 1) * cell - 3 : (y + 1) * cell - 1, x * cell + 1 : x * cell + 1 + bar] = (255, 255, 255)
    for who, agent in enumerate(state.agents):
        x, y = agent.pos
        x0, y0 = x * cell + 2, y * cell + 2
        frame[y0 : y0 + cell - 4, x0 : x0 + cell - 4] = _AGENT_RGB[who]
        # the facing: a dark notch on the side the agent looks to
        cx, cy = x * cell + cell // 2, y * cell + cell // 2
        fx, fy = agent.facing
        nx, ny = cx + fx * (cell // 2 - 4), cy + fy * (cell // 2 - 4)
        frame[ny - 2 : ny + 2, nx - 2 : nx + 2] = (20, 20, 20)
        if agent.holding is not None:
            frame[cy - quarter // 2 : cy + quarter // 2, cx - quarter // 2 : cx + quarter // 2] = _OBJECT_RGB[
                agent.holding
            ]
    return np.clip(frame, 0, 255).astype(np.uint8)


def ansi_frame(layout: Layout, state: WorldState, view: np.ndarray) -> str:
    """The kitchen as text, one character a tile: the grid characters for stations and counters,
    objects on counters in lower case (m o d c s *), an occupied grill / board / sink in lower
    case (p b w), the agents as H and R, floor the human sees '.' and floor it does not see
    blank; then a status line with the agents' facing and what they hold."""
    contents = _station_contents(layout, state)
    agents = {a.pos: (who, a) for who, a in enumerate(state.agents)}
    rows = []
    for y in range(layout.height):
        row = []
        for x in range(layout.width):
            pos = (x, y)
            ch = layout.tile(pos)
            if pos in agents:
                row.append("H" if agents[pos][0] == HUMAN else "R")
                continue
            on = state.counter_at(pos)
            if on is not None:
                row.append(_OBJECT_CHAR[on])
            elif pos in contents:
                row.append(ch.lower())
            elif ch in _TILE_CHAR:
                row.append("." if view[y, x] else " ")
            else:
                row.append(ch)
        rows.append("".join(row))
    human, robot = state.human, state.robot
    status = (
        f"tick {state.tick}  served {state.delivered}/{state.orders}  "
        f"H{_ARROW[human.facing]} {human.holding or '-'}  R{_ARROW[robot.facing]} {robot.holding or '-'}"
    )
    return "\n".join([*rows, status]) + "\n"
