"""Independent checks of a participant frame against the FOV rule (for the mask tests).

The cone is recomputed here from the frame's own `human.pos` and `facing` with plain
trigonometry, not with perception/fov.py, so a bug there cannot hide itself.
"""

from __future__ import annotations

import math
from typing import Any

PLANNER_WORDS = ("fov_aware", "baseline", "greedy", "planner", "belief")


def in_cone(origin: tuple[int, int], facing: tuple[int, int], tile: tuple[int, int], degrees: float) -> bool:
    dx, dy = tile[0] - origin[0], tile[1] - origin[1]
    if dx == 0 and dy == 0:
        return True
    if degrees >= 360:
        return True
    angle = math.degrees(abs(math.atan2(facing[0] * dy - facing[1] * dx, facing[0] * dx + facing[1] * dy)))
    return angle <= degrees / 2 + 1e-9


def cone(frame: dict[str, Any], degrees: float) -> set[tuple[int, int]]:
    human = frame["human"]
    origin, facing = tuple(human["pos"]), tuple(human["facing"])
    return {
        (x, y)
        for y in range(frame["height"])
        for x in range(frame["width"])
        if in_cone(origin, facing, (x, y), degrees)  # type: ignore[arg-type]
    }


def assert_masked(frame: dict[str, Any], degrees: float, *, robot_pos: tuple[int, int] | None = None) -> None:
    """Every listed tile is in the cone and every cone tile is listed; the robot is shown
    only inside the cone (and, given its true position, always when it is inside)."""
    shown = [tuple(t["pos"]) for t in frame["visible"]]
    assert len(shown) == len(set(shown)), "a tile is listed twice"
    expected = cone(frame, degrees)
    outside = set(shown) - expected
    assert not outside, f"tick {frame['tick']}: tiles outside the FOV were sent: {sorted(outside)}"
    missing = expected - set(shown)
    assert not missing, f"tick {frame['tick']}: FOV tiles missing: {sorted(missing)}"
    for tile in frame["visible"]:
        assert tile["object"] is None or isinstance(tile["object"], str)
        assert isinstance(tile["tile"], str) and len(tile["tile"]) == 1
    robot = frame["robot"]
    if robot is not None:
        assert tuple(robot["pos"]) in expected, f"tick {frame['tick']}: robot shown outside the FOV"
        assert robot["subtask"] is None, "the robot's plan was sent to the participant"
    if robot_pos is not None:
        assert (robot is not None) == (robot_pos in expected), f"tick {frame['tick']}: robot visibility wrong"


def assert_blind(text: str) -> None:
    lowered = text.lower()
    leaked = [w for w in PLANNER_WORDS if w in lowered]
    assert not leaked, f"participant message mentions {leaked}: {text[:300]}"
