"""Field of view: the exact cone, its range, occlusion, and the precomputed table."""

from __future__ import annotations

import math

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given, settings
from steakhouse.domain.layout import Pos, parse_layout
from steakhouse.domain.state import FACINGS
from steakhouse.perception.fov import FovConfig, fov_table, in_cone, visible_tiles

# An open room: the cone is the only thing that hides tiles (without occlusion).
ROOM = parse_layout(
    {
        "name": "room",
        "grid": "\nXMOPBWDSXXX\nX         X\nX         X\nX    1    X\nX         X\nX        2X\nXXXXXXXXXXX\n",
    }
)
# The same room with one counter at (5,2), right in front of a human at (5,3) facing up.
WALLED = parse_layout(
    {
        "name": "walled",
        "grid": "\nXMOPBWDSXXX\nX         X\nX    X    X\nX    1    X\nX         X\nX        2X\nXXXXXXXXXXX\n",
    }
)
UP, DOWN, LEFT, RIGHT = (0, -1), (0, 1), (-1, 0), (1, 0)

degrees = st.floats(min_value=1.0, max_value=360.0, allow_nan=False)
facings = st.sampled_from(FACINGS)
offsets = st.tuples(st.integers(-8, 8), st.integers(-8, 8))
cells = st.tuples(st.integers(0, ROOM.width - 1), st.integers(0, ROOM.height - 1))


def ahead(facing: Pos, k: int) -> Pos:
    return (facing[0] * k, facing[1] * k)


def mirror(offset: Pos, facing: Pos) -> Pos:
    """Reflect across the facing axis (left <-> right)."""
    return (-offset[0], offset[1]) if facing[0] == 0 else (offset[0], -offset[1])


def rotate(v: Pos) -> Pos:
    """90 degrees clockwise on screen (y grows downward): up -> right -> down -> left."""
    return (-v[1], v[0])


@settings(max_examples=80, deadline=None)
@given(deg=degrees, facing=facings, k=st.integers(1, 8))
def test_straight_ahead_is_always_visible(deg: float, facing: Pos, k: int) -> None:
    assert in_cone((0, 0), facing, ahead(facing, k), FovConfig(deg))
    assert in_cone((0, 0), facing, ahead(facing, k), FovConfig(deg, range=float(k)))


@settings(max_examples=80, deadline=None)
@given(deg=st.floats(min_value=1.0, max_value=359.9), facing=facings, k=st.integers(1, 8))
def test_straight_behind_is_never_visible_below_360(deg: float, facing: Pos, k: int) -> None:
    assert not in_cone((0, 0), facing, ahead(facing, -k), FovConfig(deg))


@settings(max_examples=150, deadline=None)
@given(deg=degrees, facing=facings, off=offsets)
def test_left_right_mirror_symmetry_and_rotation(deg: float, facing: Pos, off: Pos) -> None:
    cfg = FovConfig(deg)
    seen = in_cone((0, 0), facing, off, cfg)
    assert in_cone((0, 0), facing, mirror(off, facing), cfg) == seen
    assert in_cone((0, 0), rotate(facing), rotate(off), cfg) == seen


@settings(max_examples=80, deadline=None)
@given(facing=facings, off=offsets)
def test_360_sees_everything(facing: Pos, off: Pos) -> None:
    assert in_cone((0, 0), facing, off, FovConfig(360))


@settings(max_examples=150, deadline=None)
@given(a=degrees, b=degrees, facing=facings, off=offsets)
def test_a_narrower_cone_sees_a_subset(a: float, b: float, facing: Pos, off: Pos) -> None:
    narrow, wide = sorted((a, b))
    if in_cone((0, 0), facing, off, FovConfig(narrow)):
        assert in_cone((0, 0), facing, off, FovConfig(wide))


@settings(max_examples=150, deadline=None)
@given(deg=degrees, facing=facings, off=offsets, rng=st.floats(min_value=0.5, max_value=12.0))
def test_range_limits_by_euclidean_distance(deg: float, facing: Pos, off: Pos, rng: float) -> None:
    limited = in_cone((0, 0), facing, off, FovConfig(deg, range=rng))
    unlimited = in_cone((0, 0), facing, off, FovConfig(deg))
    assert limited == (unlimited and math.hypot(*off) <= rng + 1e-9)


@pytest.mark.parametrize(
    ("deg", "tile", "seen"),
    [
        (120, (1, 0), False),  # straight to the side: 90 degrees off, outside a 120-degree cone
        (180, (1, 0), True),  # ... and exactly on the edge of a 180-degree one (inclusive)
        (90, (1, -1), True),  # 45 degrees off: on the edge of 90
        (89, (1, -1), False),
        (120, (1, -2), True),  # about 26.6 degrees off
        (120, (2, -1), False),  # about 63.4 degrees off, just outside 60
    ],
)
def test_exact_cone_edges(deg: float, tile: Pos, seen: bool) -> None:
    assert in_cone((0, 0), UP, tile, FovConfig(deg)) is seen


def test_config_is_validated() -> None:
    for bad in ({"degrees": 0}, {"degrees": 361}, {"range": 0}, {"range": -1}):
        with pytest.raises(ValueError, match="fov"):
            FovConfig(**bad)  # type: ignore[arg-type]


# --- the table -----------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(deg=degrees, pos=st.sampled_from(ROOM.floor), facing=facings)
def test_table_agrees_with_the_cone_and_sees_own_tile(deg: float, pos: Pos, facing: Pos) -> None:
    table = fov_table(ROOM, FovConfig(deg))
    tiles_seen = table.tiles(pos, facing)
    expected = {
        (x, y) for y in range(ROOM.height) for x in range(ROOM.width) if in_cone(pos, facing, (x, y), FovConfig(deg))
    }
    assert tiles_seen == expected and pos in tiles_seen
    view = table.view(pos, facing)
    assert view.shape == (ROOM.height, ROOM.width) and int(view.sum()) == len(tiles_seen)
    assert all(table.visible(pos, facing, t) == (t in tiles_seen) for t in expected | {(0, 0), (10, 6)})
    assert visible_tiles(ROOM, pos, facing, FovConfig(deg)) == tiles_seen


@settings(max_examples=40, deadline=None)
@given(a=degrees, b=degrees, pos=st.sampled_from(ROOM.floor), facing=facings)
def test_table_narrower_is_subset_and_360_sees_all(a: float, b: float, pos: Pos, facing: Pos) -> None:
    narrow, wide = sorted((a, b))
    assert fov_table(ROOM, FovConfig(narrow)).tiles(pos, facing) <= fov_table(ROOM, FovConfig(wide)).tiles(pos, facing)
    assert len(fov_table(ROOM, FovConfig(360)).tiles(pos, facing)) == ROOM.width * ROOM.height


def test_occlusion_hides_what_is_behind_a_counter() -> None:
    me, facing = (5, 3), UP
    open_view = fov_table(WALLED, FovConfig(120)).tiles(me, facing)
    blocked = fov_table(WALLED, FovConfig(120, occlusion=True)).tiles(me, facing)
    assert {(5, 2), (5, 1), (5, 0)} <= open_view  # occlusion is off by default, as in the paper's code
    assert (5, 2) in blocked  # the counter itself is seen
    # The counter casts a shadow cone; sight lines past its sides stay clear (drawn: # seen, . not).
    #   x 0123456789A
    #   0 ..#.....#..
    #   1 ..##...##..
    #   2 ....#X#....
    #   3 .....1.....
    shadow = {(5, 1), (5, 0), (4, 1), (6, 1), (3, 0), (4, 0), (6, 0), (7, 0)}
    assert not shadow & blocked and shadow <= open_view
    assert {(4, 2), (6, 2), (3, 1), (7, 1), (2, 0), (8, 0)} <= blocked
    assert blocked <= open_view


def test_occlusion_never_adds_tiles_in_a_real_layout() -> None:
    lay = parse_layout(
        {
            "grid": (
                "\nXXXDXWXPXXXXXXX\nXX           MX\nXX 2         OX\nXX        1  XX"
                "\nXX   XBXXX   XX\nXX   XXXSX   XX\nXX           XX\nXXXXXXXXXXXXXXX\n"
            )
        }
    )
    plain, occluded = fov_table(lay, FovConfig()), fov_table(lay, FovConfig(occlusion=True))
    assert np.all(occluded.mask <= plain.mask)
    # Standing below the island, looking up, the top wall's stations are hidden behind it.
    assert plain.visible((8, 6), UP, (8, 0)) and not occluded.visible((8, 6), UP, (8, 0))
