"""What the browser tests do in the participant's page: play by clicking the subtask buttons,
and check the FOV mask in the game's pixels against the frame the server sent.

The page exposes `window.__steakhouse` (frontend/js/participant/game.js): the last and first
frames of this page load, the number of inputs sent, and the KitchenView (tile size, device
pixel ratio, `flush()` to draw the current frame at once).
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from PIL import Image
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import Page

# With empty hands, the bot goes round the kitchen's jobs in this order; holding something, it
# takes it where it goes (the frame's first offered subtask), or puts it down when that fails.
EMPTY_HANDED_ROUND = ("pickup_meat", "pickup_onion", "chop_onion", "pickup_plate", "wash_plate", "pickup_clean_plate")
BLACK = (0, 0, 0)

FRAME_JS = "() => window.__steakhouse && window.__steakhouse.lastFrame ? window.__steakhouse.lastFrame : null"
# Read the frame and the canvas in one go: JavaScript runs to completion, so no newer frame can
# be drawn between the two.
CAPTURE_JS = """() => {
  const s = window.__steakhouse;
  s.view.flush();
  return { frame: s.lastFrame, tile: s.view.tile, dpr: s.view.dpr, png: s.view.canvas.toDataURL("image/png") };
}"""


@dataclass
class PlayLog:
    clicks: list[str] = field(default_factory=list)
    ticks: list[int] = field(default_factory=list)
    held: set[str] = field(default_factory=set)  # every object the participant held
    subtasks_seen: set[str] = field(default_factory=set)  # subtasks the server said were running
    last_frame: dict[str, Any] | None = None
    trial_id: str | None = None


def wait_for_game(
    page: Page, *, min_tick: int = 0, after_trial: str | None = None, timeout_ms: int = 60_000
) -> dict[str, Any]:
    """The last frame once the game shows tick >= min_tick (of a trial other than `after_trial`:
    the page keeps the previous trial's state until the next game starts)."""
    not_that = f" && s.trialId !== {json.dumps(after_trial)}" if after_trial else ""
    page.wait_for_function(
        "() => { const s = window.__steakhouse; "
        f"return s && s.lastFrame && s.lastFrame.tick >= {min_tick}{not_that}; }}",
        timeout=timeout_ms,
    )
    return page.evaluate(FRAME_JS)


def _choose(frame: dict[str, Any], turn: int, failures: int) -> str:
    offered: list[str] = frame["subtasks"]
    if frame["human"]["holding"] is not None:
        # The carry subtask first; after repeated failures (station busy), the nearest counter.
        return "place_on_counter" if failures >= 2 and "place_on_counter" in offered else offered[0]
    return EMPTY_HANDED_ROUND[turn % len(EMPTY_HANDED_ROUND)]


def play_trial_by_clicking(page: Page, *, timeout_s: float = 180.0, during: Any = None) -> PlayLog:
    """Click subtask buttons whenever the participant is idle, until the game page goes away.

    `during(frame)` is called on every new frame (to take screenshots mid-trial).
    """
    log = PlayLog()
    deadline = time.monotonic() + timeout_s
    turn = 0
    failures = 0
    clicked_at = -10
    last_holding: str | None = None
    game = page.get_by_test_id("game")
    while game.count():
        if time.monotonic() > deadline:
            raise AssertionError(f"trial still running after {timeout_s}s; last frame {log.last_frame}")
        # The ready step before the round, and the summary after it (where the study has them).
        for step in ("round-ready", "round-summary-continue"):
            control = page.get_by_test_id(step)
            if control.count() and control.is_visible():
                with contextlib.suppress(PlaywrightError):
                    control.click(timeout=1000)
        frame = page.evaluate(FRAME_JS)
        if frame is None:
            page.wait_for_timeout(30)
            continue
        if not log.ticks or frame["tick"] != log.ticks[-1]:
            log.ticks.append(frame["tick"])
            if during is not None:
                during(frame)
        log.last_frame = frame
        log.trial_id = log.trial_id or page.evaluate("() => window.__steakhouse.trialId")
        human = frame["human"]
        if human["holding"]:
            log.held.add(human["holding"])
        if human["subtask"]:
            log.subtasks_seen.add(human["subtask"])
        if human["holding"] != last_holding:
            failures, last_holding = 0, human["holding"]
        # Idle and the server has seen our last click (one tick for it to arrive, one to act).
        if frame["status"] == "running" and human["subtask"] is None and frame["tick"] > clicked_at + 1:
            if clicked_at >= 0 and human["holding"] is not None:
                failures += 1
            name = _choose(frame, turn, failures)
            if human["holding"] is None:
                turn += 1
            button = page.get_by_test_id(f"subtask-{name}")
            try:
                button.click(timeout=1000)
                log.clicks.append(name)
                clicked_at = frame["tick"]
            except PlaywrightError:
                pass  # the buttons were rebuilt under the pointer (holding changed): next frame
        page.wait_for_timeout(30)
    return log


def _pixel(img: Image.Image, x: float, y: float) -> tuple[int, int, int]:
    r, g, b, *_ = img.getpixel((int(x), int(y)))
    return (r, g, b)


def tile_pixels(
    img: Image.Image, frame: dict[str, Any], tile: float, scale: float
) -> dict[tuple[int, int], tuple[int, int, int]]:
    """The colour at the centre of every tile of the kitchen."""
    return {
        (x, y): _pixel(img, (x + 0.5) * tile * scale, (y + 0.5) * tile * scale)
        for y in range(frame["height"])
        for x in range(frame["width"])
    }


def visible_set(frame: dict[str, Any]) -> set[tuple[int, int]]:
    return {(t["pos"][0], t["pos"][1]) for t in frame["visible"]}


def check_canvas_mask(page: Page) -> tuple[dict[str, Any], Image.Image]:
    """The canvas's own pixels: every tile outside the frame's FOV is pure black, every tile
    inside it is not. Returns the frame and the canvas image."""
    capture = page.evaluate(CAPTURE_JS)
    frame = capture["frame"]
    png = base64.b64decode(capture["png"].split(",", 1)[1])
    img = Image.open(io.BytesIO(png)).convert("RGB")
    pixels = tile_pixels(img, frame, capture["tile"], capture["dpr"])
    visible = visible_set(frame)
    hidden = set(pixels) - visible
    assert visible and hidden, f"expected both visible and hidden tiles, got {len(visible)} visible"
    lit = sorted(p for p in hidden if pixels[p] != BLACK)
    assert not lit, f"tiles outside the FOV are not black: {[(p, pixels[p]) for p in lit[:5]]}"
    dark = sorted(p for p in visible if pixels[p] == BLACK)
    assert not dark, f"tiles inside the FOV are black: {dark[:5]}"
    return frame, img


def check_screenshot_mask(
    page: Page, fovs: Callable[[int, int], list[set[tuple[int, int]]]]
) -> tuple[bytes, set[tuple[int, int]], set[tuple[int, int]]]:
    """A real screenshot of the game canvas. Frames keep arriving while it is taken, so it shows
    one of the frames from tick `before` (drawn just before) to tick `after` (read just after);
    `fovs(before, after)` gives the FOV of each of those ticks (from the server's event log).
    Tiles outside all of them must be black, tiles inside all of them must not.
    Returns the PNG and the (hidden, visible) tiles checked."""
    canvas = page.get_by_test_id("game-canvas")
    before = page.evaluate("() => { window.__steakhouse.view.flush(); return window.__steakhouse.lastFrame; }")
    png = canvas.screenshot()
    after = page.evaluate(FRAME_JS)
    tile = page.evaluate("() => window.__steakhouse.view.tile")
    img = Image.open(io.BytesIO(png)).convert("RGB")
    # The element screenshot is in CSS pixels times the device scale factor.
    scale = img.width / (before["width"] * tile)
    pixels = tile_pixels(img, before, tile, scale)
    views = fovs(before["tick"], after["tick"])
    assert visible_set(before) == views[0] and visible_set(after) == views[-1], "frames and event log disagree"
    hidden = set(pixels) - set().union(*views)
    visible = set.intersection(*views)
    assert hidden and visible
    lit = sorted(p for p in hidden if pixels[p] != BLACK)
    assert not lit, f"screenshot: tiles outside the FOV are not black: {[(p, pixels[p]) for p in lit[:5]]}"
    dark = sorted(p for p in visible if pixels[p] == BLACK)
    assert not dark, f"screenshot: tiles inside the FOV are black: {dark[:5]}"
    return png, hidden, visible
