"""End to end in real Chromium: a participant does the whole study by clicking, a researcher
watches it live and replays it; a reload mid-trial resumes the same trial at the same tick."""

from __future__ import annotations

import secrets
import time
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Browser, Page, expect

from tests.e2e.conftest import COMPLETION_CODE
from tests.e2e.player import check_canvas_mask, check_screenshot_mask, play_trial_by_clicking, wait_for_game
from tests.utils.server import LiveServer

pytestmark = pytest.mark.browser


def _admin_login(page: Page, server: LiveServer) -> None:
    page.goto(f"{server.base_url}/admin")
    page.get_by_test_id("admin-token").fill(server.admin_token)
    page.get_by_test_id("admin-login").click()
    expect(page.get_by_test_id("study-e2e")).to_be_visible()


def _participant(server: LiveServer, prolific_pid: str) -> dict[str, Any]:
    with server.client() as http:
        rows = http.get("/api/admin/studies/e2e/participants", headers=server.admin_headers).json()
    return next(p for p in rows if p["external_ids"].get("PROLIFIC_PID") == prolific_pid)


def _events(server: LiveServer, trial_id: str) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    after = -1
    with server.client() as http:
        while True:
            page = http.get(
                f"/api/admin/trials/{trial_id}/events",
                params={"after_tick": after, "limit": 1000},
                headers=server.admin_headers,
            ).json()
            rows += [e["payload"] for e in page["events"]]
            if page["next_after_tick"] is None:
                return rows
            after = page["next_after_tick"]


def _events_until(server: LiveServer, trial_id: str, ready: Any, timeout_s: float = 20.0) -> list[dict[str, Any]]:
    deadline = time.monotonic() + timeout_s
    while True:
        rows = _events(server, trial_id)
        if ready(rows) or time.monotonic() > deadline:
            return rows
        time.sleep(0.2)


def _fovs(server: LiveServer, trial_id: str, first: int, last: int) -> list[set[tuple[int, int]]]:
    """The human's FOV at each tick first..last, from the stored events (row t holds the FOV
    after the step from tick t, i.e. at tick t + 1)."""
    rows = _events_until(server, trial_id, lambda rs: any(r["tick"] >= last - 1 for r in rs))
    by_tick = {r["tick"] + 1: {(p[0], p[1]) for p in r["fov"]} for r in rows}
    return [by_tick[t] for t in range(first, last + 1)]


def _watch_live(browser: Browser, server: LiveServer, trial_id: str, shots: Path) -> None:
    """The researcher's live view of the running trial: full kitchen, FOV overlay, KB, latency."""
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    try:
        admin = context.new_page()
        _admin_login(admin, server)
        admin.goto(f"{server.base_url}/admin#/live/{trial_id}")
        status = admin.get_by_test_id("live-status")
        expect(status).to_contain_text("watching · tick")
        first = int(status.inner_text().rsplit(" ", 1)[1])
        admin.wait_for_function(
            f"() => /tick (\\d+)/.test(document.querySelector('[data-testid=live-status]').textContent) && "
            f"Number(/tick (\\d+)/.exec(document.querySelector('[data-testid=live-status]').textContent)[1]) > {first}"
        )
        expect(admin.get_by_test_id("kb-table")).to_be_visible()
        expect(admin.get_by_test_id("planner-latency")).to_contain_text("ms")
        admin.screenshot(path=str(shots / "live.png"))
    finally:
        context.close()


def test_participant_does_the_study_and_the_researcher_replays_it(
    e2e_server: LiveServer, page: Page, browser: Browser, shots: Path
) -> None:
    server = e2e_server
    pid = f"e2e-{secrets.token_hex(4)}"
    page.goto(f"{server.base_url}/study/e2e?PROLIFIC_PID={pid}&STUDY_ID=e2e-study&SESSION_ID=s1")

    # Consent, then the instructions with the picture of the kitchen and the controls.
    expect(page.get_by_text("automated browser test")).to_be_visible()
    page.get_by_test_id("consent-accept").click()
    expect(page.get_by_role("heading", name="How to play")).to_be_visible()
    page.screenshot(path=str(shots / "instructions.png"), full_page=True)
    page.get_by_test_id("start-trial").click()

    # The practice round, played to its end by clicking subtask buttons.
    expect(page.get_by_test_id("game-canvas")).to_be_visible()
    practice = play_trial_by_clicking(page)
    assert practice.clicks, "the bot never found a subtask button to click"
    assert practice.held, "the participant never picked anything up"
    assert practice.last_frame is not None and practice.last_frame["tick"] > 0

    # The real trial: mid-way, check the FOV mask in the pixels and let the researcher watch.
    page.get_by_test_id("start-trial").click()
    frame = wait_for_game(page, min_tick=30, after_trial=practice.trial_id)
    trial_id = page.evaluate("() => window.__steakhouse.trialId")
    canvas_frame, canvas_img = check_canvas_mask(page)
    canvas_img.save(shots / "game-canvas.png")
    png, hidden, visible = check_screenshot_mask(page, lambda a, b: _fovs(server, trial_id, a, b))
    (shots / "game-canvas-screenshot.png").write_bytes(png)
    assert len(hidden) > 10 and len(visible) > 3
    page.screenshot(path=str(shots / "game.png"))
    _watch_live(browser, server, trial_id, shots)
    best: list[int] = []

    def picture(frame: dict[str, Any]) -> None:
        # For the README: the first moment with the robot in view and something in hand.
        if not best and frame["robot"] and frame["human"]["holding"] and frame["status"] == "running":
            best.append(frame["tick"])
            page.screenshot(path=str(shots / "game.png"))

    real = play_trial_by_clicking(page, during=picture)
    assert real.clicks and real.ticks[-1] > frame["tick"]
    assert canvas_frame["width"] > 0

    # The questionnaire after the trial, then the completion code.
    expect(page.get_by_test_id("questionnaire-submit")).to_be_visible()
    page.get_by_test_id("questionnaire-submit").click()  # nothing answered: refused here
    expect(page.get_by_text("Please answer this question.")).to_be_visible()
    page.get_by_test_id("q-teamwork-4").check()
    page.get_by_test_id("q-comment").fill("Browser test =1+1")
    page.screenshot(path=str(shots / "questionnaire.png"), full_page=True)
    page.get_by_test_id("questionnaire-submit").click()
    expect(page.get_by_test_id("completion-code")).to_have_text(COMPLETION_CODE)
    page.screenshot(path=str(shots / "done.png"))
    assert page.js_errors == []  # type: ignore[attr-defined]

    # What the server recorded agrees with what the browser did.
    record = _participant(server, pid)
    assert record["status"] == "completed"
    done_trials = [t for t in record["trials"] if t["status"] == "done"]
    assert len(done_trials) == 2
    measured = next(t for t in record["trials"] if not t["practice"])
    assert measured["trial_id"] == trial_id
    assert measured["questionnaire"] == {"teamwork": 4, "comment": "Browser test =1+1"}
    events = _events(server, trial_id)
    assert [e["tick"] for e in events] == list(range(len(events)))
    assert events[-1]["done"] and measured["metrics"]["timesteps"] == len(events)
    assert sum(1 for e in events if e["subtask_picked"]) >= 1

    # The researcher: logs in, sees the participant done, opens the replay and steps through.
    admin = page.context.new_page()
    admin.set_viewport_size({"width": 1280, "height": 860})
    _admin_login(admin, server)
    admin.get_by_test_id("study-e2e").click()
    row = admin.locator(f"tr[data-participant='{record['participant_id']}']")
    expect(row).to_have_attribute("data-status", "completed")
    expect(row).to_contain_text("2/2")
    expect(admin.get_by_test_id("counterbalance")).to_contain_text("fov_aware/u_shaped_1")
    # Exports download with the admin token (fetched, saved as a blob); the analysis answers.
    with admin.expect_download() as download:
        admin.get_by_test_id("export-trials-csv").click()
    assert download.value.suggested_filename == "e2e-trials.csv"
    csv_text = Path(download.value.path()).read_text(encoding="utf-8")
    header = csv_text.splitlines()[0].split(",")
    assert {"participant_id", "planner", "layout", "q_teamwork"} <= set(header)
    assert record["participant_id"] in csv_text
    expect(admin.get_by_test_id("analysis")).not_to_contain_text("Loading")
    expect(admin.get_by_test_id("analysis")).not_to_contain_text("not available yet")
    admin.screenshot(path=str(shots / "dashboard.png"), full_page=True)
    row.locator(f"[data-testid=trial-replay][data-trial='{trial_id}']").click()
    admin.wait_for_function("() => window.__steakhouse && window.__steakhouse.replay")
    state = admin.evaluate("() => window.__steakhouse.replay")
    # Seeds are 64-bit: the page must show the exact one (a JavaScript number would round it).
    expect(admin.get_by_test_id("replay")).to_contain_text(f"seed {measured['seed']} ")
    assert state["index"] == 0 and state["last"] == len(events)
    for step in range(1, 4):
        admin.get_by_test_id("replay-forward").click()
        assert admin.evaluate("() => window.__steakhouse.replay.index") == step
    expect(admin.get_by_test_id("replay-tick")).to_contain_text("step 3 of")
    admin.get_by_test_id("replay-back").click()
    assert admin.evaluate("() => window.__steakhouse.replay.index") == 2
    middle = len(events) // 2
    admin.get_by_test_id("replay-scrubber").fill(str(middle))
    assert admin.evaluate("() => window.__steakhouse.replay.tick") == events[middle - 1]["tick"]
    expect(admin.get_by_test_id("kb-table")).to_be_visible()
    admin.evaluate("() => window.scrollTo(0, 0)")
    admin.screenshot(path=str(shots / "replay.png"))
    admin.get_by_test_id("replay-speed").select_option("8")
    admin.get_by_test_id("replay-play").click()
    admin.wait_for_function(f"() => window.__steakhouse.replay.index >= {middle + 5}")
    admin.get_by_test_id("replay-play").click()
    assert admin.evaluate("() => window.__steakhouse.replay.playing") is False


def test_reload_mid_trial_resumes_the_same_trial_at_the_same_tick(
    e2e_server: LiveServer, page: Page, shots: Path
) -> None:
    server = e2e_server
    pid = f"e2e-reload-{secrets.token_hex(4)}"
    page.goto(f"{server.base_url}/study/e2e?PROLIFIC_PID={pid}")

    # Keyboard only: the primary button of each page has the focus.
    expect(page.get_by_test_id("consent-accept")).to_be_focused()
    page.keyboard.press("Enter")
    expect(page.get_by_test_id("start-trial")).to_be_focused()
    page.keyboard.press("Enter")
    start = wait_for_game(page, min_tick=3)
    expect(page.get_by_test_id("game-canvas")).to_be_focused()

    # A subtask by its number key, then a step with an arrow key (which cancels the subtask).
    first_choice = start["subtasks"][0]
    page.keyboard.press("1")
    page.wait_for_function(f"() => window.__steakhouse.lastFrame.human.subtask === '{first_choice}'")
    page.keyboard.press("ArrowDown")
    # A held key auto-repeats: those keydowns (repeat = true) must not become more inputs.
    page.evaluate(
        """() => { for (let i = 0; i < 5; i++) document.activeElement.dispatchEvent(
             new KeyboardEvent("keydown", {key: "ArrowDown", code: "ArrowDown", repeat: true, bubbles: true})); }"""
    )
    page.wait_for_function("() => window.__steakhouse.lastFrame.human.subtask === null")
    assert page.evaluate("() => window.__steakhouse.inputsSent") == 2
    trial_id = page.evaluate("() => window.__steakhouse.trialId")
    before = wait_for_game(page, min_tick=start["tick"] + 25)

    page.reload()
    page.wait_for_function("() => window.__steakhouse && window.__steakhouse.firstFrame")
    resumed = page.evaluate("() => window.__steakhouse.firstFrame")
    assert page.evaluate("() => window.__steakhouse.trialId") == trial_id
    assert resumed["tick"] >= before["tick"], "the trial restarted instead of resuming"
    after = wait_for_game(page, min_tick=resumed["tick"] + 5)  # and it goes on
    page.screenshot(path=str(shots / "resumed.png"))

    # The server paused the trial while the page was away and resumed it where it stopped
    # (the rows are written in batches: wait for the one that records the pause).
    events = _events_until(server, trial_id, lambda rows: any(e.get("pauses") for e in rows))
    ticks = [e["tick"] for e in events]
    assert ticks == list(range(len(ticks))), "stored ticks have gaps or repeats"
    paused_rows = [e for e in events if e.get("pauses")]
    assert paused_rows, "no pause was recorded for the reload"
    pause = paused_rows[0]["pauses"][0]
    assert pause["reason"] == "disconnect"
    # The first tick played after the pause is the tick it paused at, the one the page resumed on.
    assert pause["tick"] == resumed["tick"] == paused_rows[0]["tick"]
    state_at_resume = events[resumed["tick"] - 1]["state"]
    assert state_at_resume["agents"][0]["pos"] == resumed["human"]["pos"]
    assert after["tick"] > resumed["tick"]
    assert page.js_errors == []  # type: ignore[attr-defined]


def test_network_outage_shows_it_and_resumes_the_same_trial_without_stray_inputs(
    e2e_server: LiveServer, page: Page, shots: Path
) -> None:
    server = e2e_server
    page.goto(f"{server.base_url}/study/e2enet?PROLIFIC_PID=e2e-net-{secrets.token_hex(4)}")
    page.get_by_test_id("consent-accept").click()
    page.get_by_test_id("start-trial").click()
    before = wait_for_game(page, min_tick=10)
    trial_id = page.evaluate("() => window.__steakhouse.trialId")
    overlay = page.get_by_test_id("reconnecting")
    expect(overlay).to_be_hidden()

    # The network goes away: the page says so, and inputs typed meanwhile are not sent (the
    # browser would otherwise hold them and deliver them late, on a stale view).
    page.context.set_offline(True)
    expect(overlay).to_be_visible(timeout=10_000)
    page.screenshot(path=str(shots / "reconnecting.png"))
    page.get_by_test_id("game-canvas").focus()
    for key in ("ArrowLeft", "e", "1", " "):
        page.keyboard.press(key)
    assert page.evaluate("() => window.__steakhouse.inputsSent") == 0
    # Long enough for the client to give the dead socket up and retry (with backoff).
    expect(page.get_by_test_id("connection-state")).to_have_text("reconnecting…", timeout=15_000)

    page.context.set_offline(False)
    expect(overlay).to_be_hidden(timeout=20_000)
    expect(page.get_by_test_id("connection-state")).to_have_text("connected")
    after = wait_for_game(page, min_tick=before["tick"] + 5)
    assert page.evaluate("() => window.__steakhouse.trialId") == trial_id
    assert page.evaluate("() => window.__steakhouse.inputsSent") == 0, "an input from the outage was sent"

    # Playable again: one key, one input, and the server acts on it.
    page.keyboard.press("1")
    page.wait_for_function(f"() => window.__steakhouse.lastFrame.human.subtask === '{after['subtasks'][0]}'")
    assert page.evaluate("() => window.__steakhouse.inputsSent") == 1
    ticks = [e["tick"] for e in _events(server, trial_id)]
    assert ticks == list(range(len(ticks)))
    assert page.js_errors == []  # type: ignore[attr-defined]
