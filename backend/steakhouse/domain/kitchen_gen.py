"""Generated kitchens: random, valid Steakhouse layouts that nobody tuned a planner on.

The paper's effects were measured on nine hand-made maps; a planner can be tuned (knowingly or
not) to those. `generate_grid(seed)` draws a closed rectangular kitchen with a few counter
islands and every station placed at random on a counter that faces the floor, so the paper
table can be run on kitchens drawn after the planner was written
(`steakhouse experiment paper-table --layouts generated:20`, `steakhouse layout generate`).

What is drawn (all from the seeded `kitchen` stream, so a seed names one kitchen for good):
a W×H room (W 9–15, H 7–11) walled by counters; 1–3 counter islands (1–2 × 2–4 tiles) kept one
floor tile off the walls, each kept only if the floor stays one connected area (so both agents
reach every station) and at least half the room stays floor; the seven stations once each (a
second grill or board with probability ¼ each) on distinct counters that touch the floor; the
human and the robot on distinct floor tiles at least three steps apart. Orders and station times
are the original maps' defaults. `layout.generate_layout(seed)` validates it like any layout
file, and `resolve_layout("generated_<seed>")` finds it by name.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from steakhouse.domain import tiles
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.tiles import NEIGHBOURS, REQUIRED_STATIONS

Pos = tuple[int, int]  # as domain.layout.Pos (layout.py builds on this module)

FAMILY = "generated"
_EXTRA = ((tiles.GRILL, 0.25), (tiles.BOARD, 0.25))
_MIN_START_DISTANCE = 3


def _floor_component(grid: list[list[str]], start: Pos) -> set[Pos]:
    seen = {start}
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in NEIGHBOURS:
            nxt = (x + dx, y + dy)
            if nxt not in seen and grid[nxt[1]][nxt[0]] == tiles.FLOOR:
                seen.add(nxt)
                queue.append(nxt)
    return seen


def _floor(grid: list[list[str]]) -> list[Pos]:
    return [(x, y) for y, row in enumerate(grid) for x, ch in enumerate(row) if ch == tiles.FLOOR]


def _connected(grid: list[list[str]]) -> bool:
    floor = _floor(grid)
    return bool(floor) and len(_floor_component(grid, floor[0])) == len(floor)


def _add_islands(grid: list[list[str]], rng: np.random.Generator, width: int, height: int) -> None:
    target = int(rng.integers(1, 4))
    for _ in range(20 * target):
        if target == 0:
            break
        w, h = (int(v) for v in rng.permutation([int(rng.integers(1, 3)), int(rng.integers(2, 5))]))
        if width - 4 - w < 0 or height - 4 - h < 0:
            continue
        x0, y0 = 2 + int(rng.integers(0, width - 4 - w + 1)), 2 + int(rng.integers(0, height - 4 - h + 1))
        block = [(x, y) for y in range(y0, y0 + h) for x in range(x0, x0 + w)]
        if any(grid[y][x] != tiles.FLOOR for x, y in block):
            continue
        for x, y in block:
            grid[y][x] = tiles.COUNTER
        if _connected(grid) and 2 * len(_floor(grid)) >= (width - 2) * (height - 2):
            target -= 1
        else:
            for x, y in block:
                grid[y][x] = tiles.FLOOR


def _faces_floor(grid: list[list[str]], pos: Pos) -> bool:
    width, height = len(grid[0]), len(grid)
    for dx, dy in NEIGHBOURS:
        x, y = pos[0] + dx, pos[1] + dy
        if 0 <= x < width and 0 <= y < height and grid[y][x] == tiles.FLOOR:
            return True
    return False


def _distance(grid: list[list[str]], a: Pos, b: Pos) -> int:
    frontier, seen, steps = [a], {a}, 0
    while frontier:
        if b in frontier:
            return steps
        nxt = []
        for x, y in frontier:
            for dx, dy in NEIGHBOURS:
                p = (x + dx, y + dy)
                if p not in seen and grid[p[1]][p[0]] == tiles.FLOOR:
                    seen.add(p)
                    nxt.append(p)
        frontier, steps = nxt, steps + 1
    return -1


def generated_name(seed: int) -> str:
    return f"generated_{seed}"


def generate_grid(seed: int) -> list[str]:
    """The grid rows of kitchen `seed` (with the '1' and '2' starts)."""
    rng = make_rng(seed, "kitchen", 0)
    width, height = int(rng.integers(9, 16)), int(rng.integers(7, 12))
    grid = [
        [tiles.COUNTER if x in (0, width - 1) or y in (0, height - 1) else tiles.FLOOR for x in range(width)]
        for y in range(height)
    ]
    _add_islands(grid, rng, width, height)
    counters = [
        (x, y)
        for y, row in enumerate(grid)
        for x, ch in enumerate(row)
        if ch == tiles.COUNTER and _faces_floor(grid, (x, y))
    ]
    # The room's corners face no floor; every other wall and island counter can hold a station.
    stations = list(REQUIRED_STATIONS) + [ch for ch, p in _EXTRA if rng.random() < p]
    chosen = rng.choice(len(counters), size=len(stations), replace=False)
    for ch, index in zip(stations, chosen, strict=True):
        x, y = counters[int(index)]
        grid[y][x] = ch
    floor = _floor(grid)
    for _ in range(200):
        a, b = (floor[int(i)] for i in rng.choice(len(floor), size=2, replace=False))
        if _distance(grid, a, b) >= _MIN_START_DISTANCE:
            break
    grid[a[1]][a[0]] = tiles.HUMAN_START
    grid[b[1]][b[0]] = tiles.ROBOT_START
    return ["".join(row) for row in grid]
