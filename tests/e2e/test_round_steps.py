"""The round's own steps in real Chromium: a ready step before it (what the round is, its
controls, Start; the server's clock waits), an end-of-round summary after it ("3 of 4 orders
delivered in 40 steps") that a study can switch off, and the header counting rounds as the
round cards do."""

from __future__ import annotations

import re
import secrets
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import serve_studies
from tests.utils.server import LiveServer

pytestmark = pytest.mark.browser

STUDY = """
slug = "{slug}"
title = "Round steps test"
horizon = 40
ready_timeout_s = 300
round_summary = {summary}
consent = "Round steps test."
instructions = "Round steps test."
[practice]
layout = "practice"
horizon = 30
[factors]
planner = ["greedy"]
layout = ["practice"]
[questionnaire]
preset = "none"
[completion]
code = "ROUND-STEPS-DONE"
"""


@pytest.fixture(scope="module")
def steps_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    studies = {
        "steps": STUDY.format(slug="steps", summary="true"),
        "nosum": STUDY.format(slug="nosum", summary="false"),
    }
    with serve_studies(tmp_path_factory.mktemp("steps"), studies, tick_hz=25.0) as server:
        yield server


def _enter(page: Page, server: LiveServer, slug: str) -> None:
    page.goto(f"{server.base_url}/study/{slug}?PROLIFIC_PID=steps-{secrets.token_hex(4)}")
    page.get_by_test_id("consent-accept").click()
    page.get_by_test_id("start-trial").click()


def _tick(page: Page) -> int:
    return int(page.evaluate("() => window.__steakhouse?.lastFrame?.tick ?? -1"))


def test_ready_step_then_summary(steps_server: LiveServer, page: Page, shots: Path) -> None:
    _enter(page, steps_server, "steps")
    ready = page.get_by_test_id("round-ready")
    expect(ready).to_be_visible()
    expect(page.get_by_text("A short practice round to try the controls.")).to_be_visible()
    expect(page.locator("#progress-text")).to_have_text("Practice · 1 round to come")
    page.wait_for_function("() => window.__steakhouse && window.__steakhouse.lastFrame")
    # The clock waits for Start: no tick passes while the participant reads (the server sends
    # no frame at all, so no wait here could see one).
    page.wait_for_timeout(1000)
    assert _tick(page) == 0
    expect(page.get_by_test_id("game-tick")).to_have_text("step 0 of 30")
    page.screenshot(path=str(shots / "round_ready.png"))
    # Inputs before Start are not sent; Start (here the Enter key on the focused button) is.
    page.keyboard.press("Enter")
    expect(ready).to_be_hidden()
    page.wait_for_function("() => window.__steakhouse.lastFrame.tick >= 3")

    summary = page.get_by_test_id("round-summary")
    expect(summary).to_be_visible(timeout=30_000)
    expect(summary).to_contain_text(re.compile(r"(\d+ of \d+ orders|All \d+ orders?) delivered in 30 steps"))
    expect(summary).to_contain_text("Practice round: done")
    page.screenshot(path=str(shots / "round_summary.png"))
    page.get_by_test_id("round-summary-continue").click()

    # The measured round: its own ready step, titled as the header counts it.
    page.get_by_test_id("start-trial").click()
    expect(page.get_by_test_id("round-ready")).to_be_visible()
    expect(page.locator(".overlay.ready h2")).to_have_text("Round 1 of 1")
    expect(page.locator("#progress-text")).to_have_text("0 of 1 rounds done")
    page.get_by_test_id("round-ready").click()
    expect(page.get_by_test_id("round-summary")).to_contain_text("delivered in 40 steps", timeout=30_000)
    page.get_by_test_id("round-summary-continue").click()
    expect(page.get_by_test_id("completion-code")).to_have_text("ROUND-STEPS-DONE")
    assert not page.js_errors  # type: ignore[attr-defined]


def test_summary_switched_off(steps_server: LiveServer, page: Page) -> None:
    _enter(page, steps_server, "nosum")
    page.get_by_test_id("round-ready").click()
    expect(page.get_by_test_id("start-trial")).to_be_visible(timeout=30_000)  # straight to the next round
    assert page.get_by_test_id("round-summary").count() == 0


@pytest.mark.parametrize(
    "device",
    [
        {"viewport": {"width": 1280, "height": 720}},
        {"viewport": {"width": 390, "height": 844}, "is_mobile": True, "has_touch": True, "device_scale_factor": 2},
    ],
    ids=["1280x720", "phone-portrait"],
)
def test_instructions_open_at_the_top_with_start_in_reach(
    steps_server: LiveServer, browser: object, device: dict
) -> None:
    context = browser.new_context(**device)  # type: ignore[attr-defined]
    try:
        page = context.new_page()
        page.goto(f"{steps_server.base_url}/study/steps?PROLIFIC_PID=instr-{secrets.token_hex(4)}")
        page.get_by_test_id("consent-accept").click()
        heading = page.get_by_role("heading", name="How to play")
        expect(heading).to_be_visible()
        start = page.get_by_test_id("start-trial")
        expect(start).to_be_focused()  # keyboard users can still press Enter at once
        assert page.evaluate("() => window.scrollY") == 0
        height = device["viewport"]["height"]
        top = heading.bounding_box()
        assert top is not None and 0 <= top["y"] < height
        box = start.bounding_box()  # sticky at the window's bottom edge, on a long page too
        assert box is not None and box["y"] + box["height"] <= height + 1
        assert page.evaluate("() => document.documentElement.scrollHeight") > 0
    finally:
        context.close()
