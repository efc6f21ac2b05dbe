"""Item: a task that turns out impossible on arrival is explained, in real Chromium.

The buttons come from what the participant knows (their KB): once they have seen the steak on
the grill, "Put meat on the grill" is no longer offered. A task chosen on knowledge that went
stale fails on arrival: here the participant fetches a clean plate while the steak cooks (its
cook time is long) and goes to take it; the grill shows it is not ready, the page says so
(`task-feedback`), and the failed attempt is in the log as before. The robot is walled in, so
what happens is the participant's doing alone and the test is deterministic.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import _require_chromium
from tests.server.wsclient import stored_events
from tests.utils.server import LiveServer, live_server

pytestmark = pytest.mark.browser

LAYOUT = '''name = "walled_robot"
family = "test"
description = "the robot walled in below; the human has the kitchen to themselves"
orders = 1
cook_time = 80
horizon = 600
grid = """
XXXXXXXXX
M 1    PX
X       D
X       W
XBOSXXXXX
X2XXXXXXX
XXXXXXXXX
"""
'''
STUDY = """
slug = "feedback"
title = "Task feedback test"
horizon = 600
consent = "Task feedback test."
instructions = "Task feedback test."
[factors]
planner = ["greedy"]
layout = ["walled_robot"]
[questionnaire]
preset = "none"
[completion]
code = "FEEDBACK-DONE"
"""


@pytest.fixture(scope="module")
def feedback_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    _require_chromium()
    root = tmp_path_factory.mktemp("feedback")
    (root / "layouts").mkdir()
    (root / "layouts" / "walled_robot.toml").write_text(LAYOUT, encoding="utf-8")
    (root / "studies").mkdir()
    (root / "studies" / "feedback.toml").write_text(STUDY, encoding="utf-8")
    env = {"STEAKHOUSE_LAYOUTS_DIR": str(root / "layouts")}
    with live_server(f"sqlite:///{root / 'db.sqlite'}", studies_dir=root / "studies", tick_hz=10.0, env=env) as server:
        yield server


def _idle_with(page: Page, holding: str | None, *, after_tick: int = -1, timeout_s: float = 30.0) -> dict:
    """The first frame after `after_tick` where the participant has no task and holds `holding`."""
    deadline = time.monotonic() + timeout_s
    frame = None
    while time.monotonic() < deadline:
        frame = page.evaluate("() => window.__steakhouse?.lastFrame ?? null")
        if (
            frame
            and frame["tick"] > after_tick
            and frame["human"]["subtask"] is None
            and frame["human"]["holding"] == holding
        ):
            return frame
        page.wait_for_timeout(50)
    raise AssertionError(f"never idle holding {holding!r}; last frame {frame}")


def _do(page: Page, name: str, then_holding: str | None) -> dict:
    """Click the task (its button may appear a few ticks late: the KB acknowledges with a delay)
    and wait until it is done: idle, holding `then_holding`, two ticks on at least."""
    button = page.get_by_test_id(f"subtask-{name}")
    button.click()
    clicked = page.evaluate("() => window.__steakhouse.lastFrame.tick")
    return _idle_with(page, then_holding, after_tick=clicked + 1)


def test_known_busy_grill_is_not_offered_and_a_failure_is_explained(
    feedback_server: LiveServer, page: Page, shots: Path
) -> None:
    page.goto(f"{feedback_server.base_url}/study/feedback?PROLIFIC_PID=fb-{secrets.token_hex(4)}")
    page.get_by_test_id("consent-accept").click()
    page.get_by_test_id("start-trial").click()
    _idle_with(page, None)
    _do(page, "pickup_meat", "meat")
    _do(page, "place_meat", None)  # the steak now cooks for 80 ticks, and the participant saw it
    frame = _do(page, "pickup_meat", "meat")
    # Their KB says the grill is busy: the only offer for the meat is a counter.
    assert frame["subtasks"] == ["place_on_counter"]
    expect(page.get_by_test_id("subtask-place_meat")).to_have_count(0)
    _do(page, "place_on_counter", None)
    _do(page, "pickup_plate", "plate")
    _do(page, "place_plate", None)
    _do(page, "wash_plate", None)
    _do(page, "pickup_clean_plate", "clean_plate")
    # Taking the steak is offered while it cooks (waiting for it is a plan); it is not ready.
    page.get_by_test_id("subtask-pickup_steak").click()
    feedback = page.get_by_test_id("task-feedback")
    expect(feedback).to_have_text("The steak is not cooked yet.", timeout=20_000)
    page.screenshot(path=str(shots / "task_feedback.png"))
    trial_id = page.evaluate("() => window.__steakhouse.trialId")
    deadline = time.monotonic() + 20
    while True:
        rows = stored_events(feedback_server, trial_id)
        failed = [r for r in rows if r["subtask_outcome"] == "failed" and r["human_subtask"] == "pickup_steak"]
        if failed or time.monotonic() > deadline:
            break
        time.sleep(0.3)
    assert failed, "the failed attempt is in the log"
    assert not page.js_errors  # type: ignore[attr-defined]
