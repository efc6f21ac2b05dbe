"""The first-person view end to end, in real headless Chromium with software WebGL (SwiftShader).

A participant plays a first-person study to the questionnaire by keys and clicks; a recorder on
the page reads what the 3D view drew for every frame (`FirstPersonView.drawn()`, the
`window.__fpvScene()` debug hook) and the test proves the robot is drawn exactly on the ticks
whose frame holds it and that nothing is drawn outside the frame's `visible` tiles. The frame
rate is measured with requestAnimationFrame while the trial runs at 5 Hz. The researcher then
replays the trial through the participant's eyes. Screenshots go to test-artifacts/e2e/ (the
README's come from there).
"""

from __future__ import annotations

import base64
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import serve_studies
from tests.e2e.player import play_trial_by_clicking, wait_for_game
from tests.utils.server import LiveServer

pytestmark = pytest.mark.browser

TICK_HZ = 5.0
MIN_FPS = 30.0
FP_STUDY = """
slug = "e2efp"
title = "First-person browser test"
view = "first_person"
fov_degrees = 120
horizon = 90
disconnect_grace_s = 60
consent = "You are taking part in an automated first-person browser test."
instructions = "Pick tasks with the buttons or walk with the arrow keys."

[practice]
layout = "practice"
planner = "greedy"
horizon = 45

[factors]
planner = ["greedy"]
layout = ["island_1"]

[questionnaire]
preset = "none"

[[questionnaire.items]]
id = "seen"
prompt = "I could tell where things were."
min = 1
max = 5

[completion]
code = "E2E-FPV-7"
"""

# Wraps the view's show(): after each frame is drawn, keep the frame's tick, robot and visible
# tiles with what the 3D view says it drew (same JavaScript turn, so they belong together).
RECORD_JS = """() => {
  const s = window.__steakhouse, v = s.view;
  if (v.__record) return;
  v.__record = [];
  const show = v.show.bind(v);
  v.show = (scene, ms) => {
    show(scene, ms);
    const f = s.lastFrame;
    v.__record.push({ tick: f.tick, robot: f.robot ? f.robot.pos : null, human: f.human,
      visible: f.visible.map((t) => t.pos), objects: f.visible.filter((t) => t.object).map((t) => t.pos),
      scene: window.__fpvScene() });
  };
}"""

FPS_JS = """async (ms) => {
  const v = window.__steakhouse.view, f0 = v.frames, t0 = performance.now(), tick0 = window.__steakhouse.lastFrame.tick;
  let n = 0;
  await new Promise((done) => {
    const step = (t) => { n += 1; if (t - t0 < ms) requestAnimationFrame(step); else done(); };
    requestAnimationFrame(step);
  });
  const s = (performance.now() - t0) / 1000;
  const tick = window.__steakhouse.lastFrame.tick;
  return { raf_fps: n / s, rendered_fps: (v.frames - f0) / s, tick, ticks: tick - tick0, seconds: s };
}"""

# For the README's pictures: full resolution for this one frame (the dynamic resolution goes
# back down within a second on this machine), read back in the same JavaScript turn as it is
# drawn, so the picture is of this frame (a page screenshot may catch the next one).
SHARP_JS = """(participant) => {
  const v = participant ? window.__steakhouse.view : window.__fpvView;
  v.ratio = 1; v.renderer.setPixelRatio(1); v.resize(); v.flush();
  return v.canvas.toDataURL("image/png");
}"""


def save_png(data_url: str, path: Path) -> None:
    path.write_bytes(base64.b64decode(data_url.split(",", 1)[1]))


@pytest.fixture(scope="module")
def fp_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    with serve_studies(tmp_path_factory.mktemp("e2efp"), {"e2efp": FP_STUDY}, tick_hz=TICK_HZ) as server:
        yield server


def _check_record(record: list[dict[str, Any]]) -> tuple[int, int]:
    """Every recorded frame: the robot drawn iff the frame has it, at its tile; nothing drawn
    off the frame's visible tiles; every object the frame lists drawn. Returns (with, without)."""
    with_robot = without_robot = 0
    for entry in record:
        visible = {tuple(p) for p in entry["visible"]}
        drawn = entry["scene"]["drawn"]
        robots = [d for d in drawn if d["kind"] == "robot"]
        if entry["robot"] is None:
            assert robots == [], f"tick {entry['tick']}: robot drawn but not in the frame"
            without_robot += 1
        else:
            assert [r["pos"] for r in robots] == [entry["robot"]], f"tick {entry['tick']}: {robots} vs {entry['robot']}"
            with_robot += 1
        # (What the human holds is drawn in its hands, on its own tile, which is always visible.)
        off = [d for d in drawn if tuple(d["pos"]) not in visible]
        assert off == [], f"tick {entry['tick']}: drawn outside the frame's visible tiles: {off[:3]}"
        assert not any(d["remembered"] for d in drawn)
        drawn_tiles = {tuple(d["pos"]) for d in drawn if d["kind"] == "tile"}
        assert drawn_tiles == visible, f"tick {entry['tick']}: tiles drawn {len(drawn_tiles)} vs visible {len(visible)}"
        object_tiles = {tuple(d["pos"]) for d in drawn if d["kind"] == "object"}
        assert {tuple(p) for p in entry["objects"]} == object_tiles, f"tick {entry['tick']}: objects"
        held = [d for d in drawn if d.get("by") == "human"]
        assert [d["name"] for d in held] == ([entry["human"]["holding"]] if entry["human"]["holding"] else [])
    return with_robot, without_robot


def test_participant_plays_first_person_to_the_questionnaire(fp_server: LiveServer, gl_page: Page, shots: Path) -> None:
    page, server = gl_page, fp_server
    page.goto(f"{server.base_url}/study/e2efp?participant=fp-{secrets.token_hex(4)}")
    page.get_by_test_id("consent-accept").click()
    page.get_by_test_id("start-trial").click()

    # Practice, in first person: the canvas keeps its test id and is a WebGL canvas.
    expect(page.get_by_test_id("game-canvas")).to_be_visible()
    wait_for_game(page, min_tick=1)
    page.wait_for_function("() => typeof window.__fpvScene === 'function'")
    page.evaluate(RECORD_JS)
    # Keys: turn and walk; the frame's facing follows the arrow keys. (A key pressed while the
    # page thinks frames are late is refused by design, so a press may be repeated.)
    for key, facing in (("ArrowLeft", [-1, 0]), ("ArrowDown", [0, 1]), ("ArrowRight", [1, 0]), ("ArrowUp", [0, -1])):
        for _ in range(3):
            tick = page.evaluate("() => window.__steakhouse.lastFrame.tick")
            page.get_by_test_id("game-canvas").press(key)
            page.wait_for_function(f"() => window.__steakhouse.lastFrame.tick >= {tick + 3}")
            if page.evaluate("() => window.__steakhouse.lastFrame.human.facing") == facing:
                break
        else:
            raise AssertionError(f"{key} never turned the human to {facing}")
    practice = play_trial_by_clicking(page, timeout_s=120)
    assert practice.clicks
    record = page.evaluate("() => window.__steakhouse.view.__record")

    # The measured trial, first person too, recorded frame by frame.
    page.get_by_test_id("start-trial").click()
    wait_for_game(page, min_tick=1, after_trial=practice.trial_id)
    page.wait_for_function("() => typeof window.__fpvScene === 'function'")
    page.evaluate(RECORD_JS)
    # Frame rate while the trial runs at 5 Hz, once the dynamic resolution has settled (it
    # starts at full resolution and adjusts once a second).
    page.wait_for_timeout(3000)
    fps = page.evaluate(FPS_JS, 4000)
    fps["pixel_ratio"] = page.evaluate("() => window.__steakhouse.view.ratio")
    print(f"first-person frame rate: {fps}")
    (shots / "fpv-fps.txt").write_text(f"{fps}\n", encoding="utf-8")
    assert fps["ticks"] >= 15, fps  # the game really ran meanwhile (5 Hz for 4 s)
    assert fps["rendered_fps"] >= MIN_FPS, fps
    # Enter VR is offered only where immersive VR is supported: not in headless Chromium.
    expect(page.get_by_test_id("enter-vr")).to_be_hidden()
    shot: list[int] = []

    def picture(frame: dict[str, Any]) -> None:
        if not shot and frame["robot"] and frame["status"] == "running":
            shot.append(frame["tick"])
            save_png(page.evaluate(SHARP_JS, True), shots / "first-person-canvas.png")
            page.screenshot(path=str(shots / "first-person.png"))

    real = play_trial_by_clicking(page, timeout_s=120, during=picture)
    assert real.clicks
    record += page.evaluate("() => window.__steakhouse.view.__record")
    assert len(record) >= 60, len(record)
    with_robot, without_robot = _check_record(record)
    assert with_robot and without_robot, (with_robot, without_robot)  # both cases were checked
    expect(page.get_by_test_id("questionnaire-submit")).to_be_visible()
    page.screenshot(path=str(shots / "first-person-questionnaire.png"), full_page=True)
    page.get_by_test_id("q-seen-4").check()
    page.get_by_test_id("questionnaire-submit").click()
    expect(page.get_by_test_id("completion-code")).to_have_text("E2E-FPV-7")
    assert page.js_errors == []  # type: ignore[attr-defined]

    # The researcher replays the trial through the participant's eyes.
    admin = page.context.new_page()
    admin_errors: list[str] = []
    admin.on("pageerror", lambda exc: admin_errors.append(str(exc)))
    admin.set_viewport_size({"width": 1280, "height": 860})
    admin.goto(f"{server.base_url}/admin")
    admin.get_by_test_id("admin-token").fill(server.admin_token)
    admin.get_by_test_id("admin-login").click()
    admin.get_by_test_id("study-e2efp").click()
    admin.locator(f"[data-testid=trial-replay][data-trial='{real.trial_id}']").click()
    admin.wait_for_function("() => window.__steakhouse && window.__steakhouse.replay")
    expect(admin.get_by_test_id("replay-eyes-canvas")).to_be_hidden()
    admin.get_by_test_id("replay-eyes").click()
    admin.wait_for_function("() => window.__steakhouse.replay.eyes && typeof window.__fpvScene === 'function'")
    expect(admin.get_by_test_id("replay-eyes-canvas")).to_be_visible()
    expect(admin.get_by_test_id("replay-canvas")).to_be_hidden()
    rows = _events(server, real.trial_id)
    in_view = [i for i, r in enumerate(rows, start=1) if r["robot_in_fov"]]
    out_of_view = [i for i, r in enumerate(rows, start=1) if not r["robot_in_fov"]]
    assert in_view and out_of_view
    picked = in_view[:: max(1, len(in_view) // 5)][:5] + out_of_view[:: max(1, len(out_of_view) // 5)][:5]
    for step in picked:
        admin.get_by_test_id("replay-scrubber").fill(str(step))
        row = rows[step - 1]
        scene = admin.evaluate("() => window.__fpvScene()")
        fov = {tuple(p) for p in row["fov"]}
        robots = [d["pos"] for d in scene["drawn"] if d["kind"] == "robot"]
        replay = admin.evaluate("() => window.__steakhouse.replay")
        assert replay["index"] == step and replay["tick"] == row["tick"], (step, replay, admin_errors)
        want = [row["state"]["agents"][1]["pos"]] if row["robot_in_fov"] else []
        assert robots == want, (step, row["tick"], scene["eyes"], admin_errors)
        assert all(tuple(d["pos"]) in fov for d in scene["drawn"]), step
        assert {tuple(d["pos"]) for d in scene["drawn"] if d["kind"] == "tile"} == fov, step
        assert scene["eyes"]["pos"] == row["state"]["agents"][0]["pos"]
    admin.get_by_test_id("replay-scrubber").fill(str(in_view[len(in_view) // 2]))
    admin.evaluate("() => window.scrollTo(0, 0)")
    save_png(admin.evaluate(SHARP_JS, False), shots / "replay-eyes-canvas.png")
    admin.screenshot(path=str(shots / "replay-eyes.png"))
    admin.get_by_test_id("replay-eyes").click()
    expect(admin.get_by_test_id("replay-canvas")).to_be_visible()
    assert admin.evaluate("() => window.__steakhouse.replay.eyes") is False
    assert admin_errors == []


def _events(server: LiveServer, trial_id: str) -> list[dict[str, Any]]:
    with server.client() as http:
        body = http.get(f"/api/admin/trials/{trial_id}/events?limit=5000", headers=server.admin_headers).json()
    return [e["payload"] for e in body["events"]]


# The renderer alone, on scenes built here: remembered tiles (remember_seen) are drawn dimmed and
# marked, only where they were seen; the robot is never remembered; without remember_seen a
# tile leaves the picture as soon as it leaves the frame.
VIEW_JS = """async (remember) => {
  const { FirstPersonView } = await import("/static/js/render/first_person.js");
  const { fromFrame } = await import("/static/js/render/scene.js");
  const wrap = document.createElement("div");
  wrap.style.width = "640px"; wrap.style.height = "360px";
  const canvas = document.createElement("canvas");
  wrap.append(canvas); document.body.append(wrap);
  const view = new FirstPersonView(canvas, { container: wrap, fovDegrees: 90, rememberSeen: remember });
  const frame = (visible, robot, facing) => ({ tick: 0, width: 5, height: 3, visible,
    human: { pos: [2, 1], facing, holding: "onion", subtask: null }, robot, orders_left: 1, subtasks: [] });
  const t = (x, y, tile, object = null) => ({ pos: [x, y], tile, object });
  const out = [];
  view.show(fromFrame(frame([t(2, 0, "X", "meat"), t(2, 1, " "), t(1, 1, " ")],
    { pos: [1, 1], facing: [1, 0], holding: "plate" }, [0, -1])), 0);
  view.flush(); out.push(view.drawn());
  view.show(fromFrame(frame([t(3, 1, " "), t(4, 1, "S"), t(2, 1, " ")], null, [1, 0])), 0);
  view.flush(); out.push(view.drawn());
  const eyes = view.eyes();
  view.destroy(); wrap.remove();
  return { out, eyes };
}"""


@pytest.mark.parametrize("remember", [False, True])
def test_view_draws_the_scene_and_remembers_only_when_asked(
    fp_server: LiveServer, gl_page: Page, remember: bool
) -> None:
    gl_page.goto(f"{fp_server.base_url}/healthz")
    result = gl_page.evaluate(VIEW_JS, remember)
    first, second = result["out"]
    key = lambda d: (d["kind"], d["name"], tuple(d["pos"]), d["remembered"])  # noqa: E731
    assert sorted(map(key, first)) == sorted(
        [
            ("tile", "counter", (2, 0), False),
            ("object", "meat", (2, 0), False),
            ("tile", "floor", (2, 1), False),
            ("tile", "floor", (1, 1), False),
            ("robot", "robot", (1, 1), False),
            ("held", "plate", (1, 1), False),
            ("held", "onion", (2, 1), False),
        ]
    )
    now = [
        ("tile", "floor", (3, 1), False),
        ("tile", "serving", (4, 1), False),
        ("tile", "floor", (2, 1), False),
        ("held", "onion", (2, 1), False),
    ]
    remembered = [("tile", "counter", (2, 0), True), ("object", "meat", (2, 0), True), ("tile", "floor", (1, 1), True)]
    assert sorted(map(key, second)) == sorted(now + (remembered if remember else []))
    assert result["eyes"]["pos"] == [2, 1] and result["eyes"]["hfov"] == 90


# "Enter VR" against a stand-in for navigator.xr (headless Chromium has no XR device): hidden
# when immersive-vr is unsupported or WebXR is absent, shown when supported, and a click asks
# for an immersive-vr session and hands it to the view.
XR_JS = """async (supported) => {
  const calls = [];
  const xr = supported === null ? undefined : {
    isSessionSupported: async (mode) => { calls.push(["supported?", mode]); return supported; },
    requestSession: async (mode, options) => {
      calls.push(["request", mode, options]);
      return { addEventListener() {}, end: async () => {} };
    },
  };
  Object.defineProperty(navigator, "xr", { value: xr, configurable: true });
  const { vrButton } = await import("/static/js/render/xr.js");
  const sessions = [];
  const view = { useXrSession: async (s) => { sessions.push(s); } };
  const button = vrButton(document.body, view);
  await new Promise((r) => setTimeout(r, 50));
  const shown = !button.hidden;
  if (shown) { button.click(); await new Promise((r) => setTimeout(r, 50)); }
  const result = { shown, calls, sessions: sessions.length, text: button.textContent };
  button.remove();
  return result;
}"""


@pytest.mark.parametrize(("supported", "shown"), [(None, False), (False, False), (True, True)])
def test_enter_vr_only_where_immersive_vr_is_supported(
    fp_server: LiveServer, gl_page: Page, supported: bool | None, shown: bool
) -> None:
    gl_page.goto(f"{fp_server.base_url}/healthz")
    result = gl_page.evaluate(XR_JS, supported)
    assert result["shown"] is shown
    if supported is not None:
        assert result["calls"][0] == ["supported?", "immersive-vr"]
    if shown:
        assert result["calls"][1][:2] == ["request", "immersive-vr"]
        assert result["sessions"] == 1 and result["text"] == "Exit VR"
