"""Field of view: the one visibility function used by the human model, the planner's model of
the human, the participant's masked frame and the metrics.

A tile is visible when the angle between the agent's facing and the line from the centre of the
agent's tile to the tile's centre is at most fov_degrees / 2 (inclusive), it lies within
`fov_range` tiles (Euclidean, centre to centre; None = unlimited), and, with `occlusion` on, no
counter or station lies strictly between the two centres. The agent's own tile is always visible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos
from steakhouse.domain.state import FACING_INDEX, FACINGS

_EPS = 1e-9


@dataclass(frozen=True)
class FovConfig:
    degrees: float = 120.0
    range: float | None = None
    occlusion: bool = False

    def __post_init__(self) -> None:
        if not 0 < self.degrees <= 360:
            raise ValueError(f"fov degrees must be in (0, 360], got {self.degrees}")
        if self.range is not None and self.range <= 0:
            raise ValueError(f"fov range must be positive, got {self.range}")


def in_cone(origin: Pos, facing: tuple[float, float], tile: Pos, cfg: FovConfig) -> bool:
    """Pure geometry (no walls): is `tile` inside the cone from `origin` along `facing`?"""
    vx, vy = tile[0] - origin[0], tile[1] - origin[1]
    if vx == 0 and vy == 0:
        return True
    norm = math.hypot(vx, vy)
    if cfg.range is not None and norm > cfg.range + _EPS:
        return False
    if cfg.degrees >= 360:
        return True
    fnorm = math.hypot(*facing)
    cos = (vx * facing[0] + vy * facing[1]) / (norm * fnorm)
    angle = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
    return angle <= cfg.degrees / 2 + _EPS


def _blocked(layout: Layout, a: Pos, b: Pos) -> bool:
    """Does a non-floor tile lie strictly between the centres of a and b? (fine sampling)"""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = max(abs(dx), abs(dy)) * 8
    for k in range(1, n):
        t = k / n
        x, y = a[0] + dx * t, a[1] + dy * t
        # A sample exactly on a tile edge belongs to neither side: skip, so diagonals between
        # two counters touching at a corner stay visible (the line passes the corner itself).
        if abs(x - round(x) - 0.5) < _EPS or abs(y - round(y) - 0.5) < _EPS:
            continue
        cell = (round(x), round(y))
        if cell in (a, b):
            continue
        if layout.tile(cell) != tiles.FLOOR:
            return True
    return False


def visible_tiles(layout: Layout, pos: Pos, facing: Pos, cfg: FovConfig) -> frozenset[Pos]:
    """All tiles of the layout that an agent at `pos` facing `facing` sees."""
    return fov_table(layout, cfg).tiles(pos, facing)


class FovTable:
    """Visibility precomputed for every (floor position, facing) of a layout.

    `mask[y, x, f]` is an (H, W) boolean array; sets are built lazily and cached.
    """

    def __init__(self, layout: Layout, cfg: FovConfig) -> None:
        self.layout, self.cfg = layout, cfg
        h, w = layout.height, layout.width
        self.mask = np.zeros((h, w, 4, h, w), dtype=bool)
        cells = [(x, y) for y in range(h) for x in range(w)]
        for ox, oy in layout.floor:
            for f, facing in enumerate(FACINGS):
                m = self.mask[oy, ox, f]
                for cx, cy in cells:
                    if in_cone((ox, oy), facing, (cx, cy), cfg) and not (
                        cfg.occlusion and _blocked(layout, (ox, oy), (cx, cy))
                    ):
                        m[cy, cx] = True
        self._sets: dict[tuple[Pos, int], frozenset[Pos]] = {}
        self._ordered: dict[tuple[Pos, int], tuple[Pos, ...]] = {}

    def visible(self, pos: Pos, facing: Pos, tile: Pos) -> bool:
        return bool(self.mask[pos[1], pos[0], FACING_INDEX[facing], tile[1], tile[0]])

    def view(self, pos: Pos, facing: Pos) -> np.ndarray:
        return self.mask[pos[1], pos[0], FACING_INDEX[facing]]

    def tiles(self, pos: Pos, facing: Pos) -> frozenset[Pos]:
        key = (pos, FACING_INDEX[facing])
        found = self._sets.get(key)
        if found is None:
            ys, xs = np.nonzero(self.mask[pos[1], pos[0], key[1]])
            found = frozenset(zip(xs.tolist(), ys.tolist(), strict=True))
            self._sets[key] = found
        return found

    def ordered(self, pos: Pos, facing: Pos) -> tuple[Pos, ...]:
        """The visible tiles in reading order (row by row): what a tick records and a frame shows."""
        key = (pos, FACING_INDEX[facing])
        found = self._ordered.get(key)
        if found is None:
            found = tuple(sorted(self.tiles(pos, facing), key=lambda p: (p[1], p[0])))
            self._ordered[key] = found
        return found


@lru_cache(maxsize=64)
def fov_table(layout: Layout, cfg: FovConfig) -> FovTable:
    return FovTable(layout, cfg)
