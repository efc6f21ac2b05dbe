"""The participant's page on the screens they bring, in real Chromium: during a trial the
kitchen and every offered task button are inside the window and the page does not scroll, at
1280x720, 1024x600, a phone in portrait (touch emulation) and after resizing; a trial played by
taps on the touch pad; and the browser check before consent, which screens a participant on a
slow connection out without taking their counterbalancing slot."""

from __future__ import annotations

import contextlib
import csv
import io
import secrets
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import Browser, BrowserContext, Page, Playwright, expect, sync_playwright
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import TimeoutError as PlaywrightTimeout

from tests.e2e.conftest import CHROMIUM, CHROMIUM_ARGS, GL_ARGS, _require_chromium
from tests.utils.server import LiveServer, live_server
from tests.utils.slow_proxy import slow_proxy

pytestmark = pytest.mark.browser

TICK_HZ = 10.0
FIT_STUDY = """
slug = "fit"
title = "Layout test"
horizon = 3000
consent = "Layout test."
instructions = "Layout test."
[factors]
planner = ["greedy"]
layout = ["island_1"]
[questionnaire]
preset = "none"
[completion]
code = "FIT-DONE"
"""
TOUCH_STUDY = """
slug = "touch"
title = "Touch test"
consent = "Touch test."
instructions = "Touch test."
[practice]
layout = "practice"
# 12 s at TICK_HZ: room for 15 taps of one a tick when a loaded machine makes the page miss ticks.
horizon = 120
[factors]
planner = ["greedy"]
layout = ["island_1"]
[questionnaire]
preset = "none"
[completion]
code = "TOUCH-DONE"
"""
FIT_FP_STUDY = FIT_STUDY.replace('slug = "fit"', 'slug = "fitfp"\nview = "first_person"')
DESKTOP_ONLY_STUDY = FIT_STUDY.replace('slug = "fit"', 'slug = "desk"') + "[requirements]\ndesktop_only = true\n"
# Two conditions: a balanced Latin square of two orders, so who takes which order shows.
SLOTS_STUDY = """
slug = "slots"
title = "Slot test"
consent = "Slot test."
instructions = "Slot test."
[factors]
planner = ["greedy"]
layout = ["island_1", "u_shaped_1"]
[questionnaire]
preset = "none"
[requirements]
max_round_trip_ms = 150
[completion]
code = "SLOTS-DONE"
"""
DESKTOP = {"viewport": {"width": 1280, "height": 720}}
TOUCH_LAPTOP = {"viewport": {"width": 1024, "height": 600}, "has_touch": True}
PHONE = {"viewport": {"width": 390, "height": 844}, "device_scale_factor": 2, "has_touch": True, "is_mobile": True}
# Read in one go, so the buttons cannot be rebuilt between two measurements.
LAYOUT_JS = """() => {
  const box = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
  const s = window.__steakhouse;
  const testids = (sel) => [...document.querySelectorAll(sel)].map((el) => [el.dataset.testid, box(el)]);
  // Elements that are drawn on top at their centre and near each corner: nothing covers them.
  const controls = "[data-testid^=subtask-], [data-testid^=touch-], [data-testid=game-canvas]";
  const covered = [...document.querySelectorAll(controls)]
    .filter((el) => {
      const [l, t, r, b] = box(el);
      const points = [[(l + r) / 2, (t + b) / 2], [l + 8, t + 8], [r - 8, t + 8], [l + 8, b - 8], [r - 8, b - 8]];
      return points.some(([x, y]) => !el.contains(document.elementFromPoint(x, y)));
    })
    .map((el) => el.dataset.testid);
  return {
    frame: s.lastFrame,
    canvas: box(document.querySelector("[data-testid=game-canvas]")),
    panel: box(document.querySelector(".side-panel")),
    buttons: testids("[data-testid^=subtask-]"),
    pads: testids("[data-testid^=touch-]"),
    width: innerWidth,
    height: innerHeight,
    scrollHeight: document.scrollingElement.scrollHeight,
    scrollWidth: document.scrollingElement.scrollWidth,
    scrollY: scrollY,
    covered,
  };
}"""


@pytest.fixture(scope="module")
def screens_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    _require_chromium()
    root = tmp_path_factory.mktemp("screens")
    studies = root / "studies"
    studies.mkdir()
    for slug, text in (
        ("fit", FIT_STUDY),
        ("fitfp", FIT_FP_STUDY),
        ("touch", TOUCH_STUDY),
        ("slots", SLOTS_STUDY),
        ("desk", DESKTOP_ONLY_STUDY),
    ):
        (studies / f"{slug}.toml").write_text(text, encoding="utf-8")
    with live_server(f"sqlite:///{root / 'steakhouse.db'}", studies_dir=studies, tick_hz=TICK_HZ) as server:
        yield server


# One Playwright for the module (the sync API allows only one per thread at a time), and from it
# the plain browser, one with software WebGL (first person) and one with WebGL switched off.
@pytest.fixture(scope="module")
def playwright() -> Iterator[Playwright]:
    _require_chromium()
    with sync_playwright() as pw:
        yield pw


def _launch(playwright: Playwright, args: list[str]) -> Iterator[Browser]:
    chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=args)
    try:
        yield chromium
    finally:
        chromium.close()


@pytest.fixture(scope="module")
def browser(playwright: Playwright) -> Iterator[Browser]:
    yield from _launch(playwright, CHROMIUM_ARGS)


@pytest.fixture(scope="module")
def gl_browser(playwright: Playwright) -> Iterator[Browser]:
    yield from _launch(playwright, GL_ARGS)


@pytest.fixture(scope="module")
def no_gl_browser(playwright: Playwright) -> Iterator[Browser]:
    yield from _launch(playwright, [*CHROMIUM_ARGS, "--disable-webgl"])


def _context(browser: Browser, device: dict[str, Any]) -> BrowserContext:
    return browser.new_context(**device)


def _page(context: BrowserContext) -> Page:
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.js_errors = errors  # type: ignore[attr-defined]
    return page


def _start_first_trial(page: Page, url: str) -> dict[str, Any]:
    page.goto(url)
    # The browser check passes on loopback and goes on to consent by itself.
    page.get_by_test_id("consent-accept").click()
    page.get_by_test_id("start-trial").click()
    page.wait_for_function(
        "() => window.__steakhouse && window.__steakhouse.lastFrame && window.__steakhouse.lastFrame.tick >= 2"
    )
    return page.evaluate("() => window.__steakhouse.lastFrame")


def _inside(box: list[float], width: int, height: int) -> bool:
    left, top, right, bottom = box
    return right > left and bottom > top and left >= 0 and top >= 0 and right <= width + 0.5 and bottom <= height + 0.5


def _within(box: list[float], outer: list[float]) -> bool:
    return box[0] >= outer[0] and box[1] >= outer[1] and box[2] <= outer[2] and box[3] <= outer[3]


def assert_fits(page: Page, *, touch: bool = False) -> dict[str, Any]:
    """The canvas and every offered task button inside the window, no page scrolling."""
    m = page.evaluate(LAYOUT_JS)
    w, h = m["width"], m["height"]
    offered = {f"subtask-{name}" for name in m["frame"]["subtasks"]}
    shown = {testid for testid, _ in m["buttons"]}
    assert offered == shown, f"buttons {shown} but the frame offers {offered}"
    assert _inside(m["canvas"], w, h), f"canvas {m['canvas']} outside the {w}x{h} window"
    outside = [(t, b) for t, b in m["buttons"] if not _inside(b, w, h)]
    assert not outside, f"task buttons outside the {w}x{h} window: {outside}"
    assert m["scrollHeight"] <= h and m["scrollWidth"] <= w, (
        f"page scrolls: {m['scrollWidth']}x{m['scrollHeight']} in {w}x{h}"
    )
    assert m["scrollY"] == 0
    assert m["covered"] == [], f"covered by something else: {m['covered']}"
    spilt = [t for t, b in [*m["buttons"], *m["pads"]] if not _within(b, m["panel"])]
    assert not spilt, f"controls spill out of the panel {m['panel']}: {spilt}"
    if touch:
        pads = dict(m["pads"])
        assert set(pads) == {f"touch-{a}" for a in ("up", "down", "left", "right", "stay", "interact")}
        for testid, box in [*m["buttons"], *m["pads"]]:
            assert box[2] - box[0] >= 44 and box[3] - box[1] >= 44, f"{testid} is smaller than 44 px: {box}"
            assert _inside(box, w, h), f"{testid} outside the window: {box}"
    else:
        assert m["pads"] == [], "touch controls shown without a touch screen"
    return m


def _size(box: list[float]) -> tuple[float, float]:
    return box[2] - box[0], box[3] - box[1]


def _area(box: list[float]) -> float:
    width, height = _size(box)
    return width * height


@contextmanager
def _trial_page(
    browser: Browser, server: LiveServer, slug: str, device: dict[str, Any], size: tuple[int, int]
) -> Iterator[Page]:
    """A participant of `slug` in a trial, in a window of `size`; no page errors meanwhile."""
    context = _context(browser, {**device, "viewport": {"width": size[0], "height": size[1]}})
    try:
        page = _page(context)
        _start_first_trial(page, f"{server.base_url}/study/{slug}?PROLIFIC_PID={slug}-{secrets.token_hex(4)}")
        yield page
        assert page.js_errors == []  # type: ignore[attr-defined]
    finally:
        context.close()


def _resize_and_check(page: Page, width: int, height: int, *, touch: bool = False) -> dict[str, Any]:
    size_js = (
        "() => { const r = document.querySelector('[data-testid=game-canvas]').getBoundingClientRect();"
        " return r.width * r.height; }"
    )
    before = page.evaluate(size_js)
    page.set_viewport_size({"width": width, "height": height})
    with contextlib.suppress(PlaywrightTimeout):  # the same size can be right for the new window
        page.wait_for_function(f"() => ({size_js})() !== {before}", timeout=3000)
    page.wait_for_timeout(100)
    return assert_fits(page, touch=touch)


@pytest.mark.parametrize(
    ("device", "size"),
    [(DESKTOP, (1280, 720)), (DESKTOP, (1024, 600)), (PHONE, (390, 844)), (TOUCH_LAPTOP, (1024, 600))],
    ids=["1280x720", "1024x600", "phone-390x844", "touch-laptop-1024x600"],
)
def test_kitchen_and_every_task_fit_without_scrolling(
    browser: Browser, screens_server: LiveServer, shots: Path, device: dict[str, Any], size: tuple[int, int]
) -> None:
    touch = bool(device.get("has_touch"))
    with _trial_page(browser, screens_server, "fit", device, size) as page:
        first = assert_fits(page, touch=touch)
        # Empty-handed at the start: the three pick-ups (station tasks are offered once the
        # participant's KB knows a station is ready for them: perception/task_offer.py).
        assert len(first["buttons"]) == 3
        name = f"{'touch-' if touch else ''}{size[0]}x{size[1]}"
        page.screenshot(path=str(shots / f"fit-{name}.png"))
        # The canvas uses the room the panel leaves.
        canvas_w, canvas_h = _size(first["canvas"])
        assert canvas_w >= 0.5 * size[0] or canvas_h >= 0.45 * size[1], f"canvas {canvas_w}x{canvas_h} is small"
        if device is TOUCH_LAPTOP:
            _resize_and_check(page, 1280, 720, touch=True)
        elif touch:
            # A smaller phone, and the page still fits.
            _resize_and_check(page, 360, 640, touch=True)
            page.screenshot(path=str(shots / "fit-phone-360x640.png"))
        else:
            smaller = _resize_and_check(page, size[0] - 180, size[1] - 60)
            larger = _resize_and_check(page, 1600, 900)
            assert _area(larger["canvas"]) > _area(smaller["canvas"]), "the canvas did not grow with the window"
            # Tall and narrow (a window dragged thin): the panel goes under the kitchen.
            tall = _resize_and_check(page, 700, 1000)
            assert tall["buttons"][0][1][1] > tall["canvas"][3], "panel not under the kitchen"
            page.screenshot(path=str(shots / "fit-700x1000.png"))


def test_a_full_hd_window_gets_a_kitchen_scaled_to_it(browser: Browser, screens_server: LiveServer) -> None:
    """At 1920x1080 the kitchen fills the room the panel leaves (it stayed 792x528 before)."""
    with _trial_page(browser, screens_server, "fit", DESKTOP, (1920, 1080)) as page:
        big = assert_fits(page)
        canvas_w, canvas_h = _size(big["canvas"])
        room_w, room_h = big["panel"][0] - big["canvas"][0], 1080 - big["canvas"][1]
        assert canvas_w >= 0.8 * room_w or canvas_h >= 0.8 * room_h, (
            f"canvas {canvas_w}x{canvas_h} in {room_w}x{room_h}"
        )


def test_a_phone_turned_to_landscape_mid_trial_keeps_every_control_in_view(
    browser: Browser, screens_server: LiveServer, shots: Path
) -> None:
    """Turned on its side mid-trial, a phone lays the panel out for landscape: the six tasks and
    all six pad keys (44 px or more) inside the window, nothing scrolls; and back again."""
    with _trial_page(browser, screens_server, "fit", PHONE, (390, 844)) as page:
        assert_fits(page, touch=True)
        landscape = _resize_and_check(page, 844, 390, touch=True)
        assert len(landscape["pads"]) == 6
        page.screenshot(path=str(shots / "fit-phone-landscape-844x390.png"))
        _resize_and_check(page, 640, 360, touch=True)  # a small phone on its side
        _resize_and_check(page, 390, 844, touch=True)


@pytest.mark.parametrize(("device", "size"), [(DESKTOP, (1024, 600)), (PHONE, (390, 844))], ids=["1024x600", "phone"])
def test_first_person_view_fits_the_same_way(
    gl_browser: Browser, screens_server: LiveServer, shots: Path, device: dict[str, Any], size: tuple[int, int]
) -> None:
    with _trial_page(gl_browser, screens_server, "fitfp", device, size) as page:
        m = assert_fits(page, touch=bool(device.get("has_touch")))
        canvas_w, canvas_h = _size(m["canvas"])
        assert canvas_w >= 0.5 * size[0] or canvas_h >= 0.4 * size[1], f"3-D view {canvas_w}x{canvas_h} is small"
        page.screenshot(path=str(shots / f"fit-first-person-{size[0]}x{size[1]}.png"))
        if not device.get("has_touch"):
            _resize_and_check(page, 1280, 720)


def test_no_webgl_for_a_first_person_study_is_screened_out_with_its_reason(
    no_gl_browser: Browser, screens_server: LiveServer
) -> None:
    pid = f"nogl-{secrets.token_hex(4)}"
    context = _context(no_gl_browser, DESKTOP)
    try:
        page = _page(context)
        page.goto(f"{screens_server.base_url}/study/fitfp?PROLIFIC_PID={pid}")
        reason = page.get_by_test_id("check-reason-webgl")
        expect(reason).to_be_visible(timeout=20_000)
        expect(reason).to_contain_text("hardware acceleration")
        expect(page.get_by_test_id("check-reason-round_trip")).to_have_count(0)
    finally:
        context.close()
    rows = _admin(screens_server, "/api/admin/studies/fitfp/participants")
    record = next(p for p in rows if p["external_ids"].get("PROLIFIC_PID") == pid)
    assert record["status"] == "screened_out" and record["check_reason"].startswith("webgl: WebGL unavailable")


def _events(server: LiveServer, trial_id: str) -> list[dict[str, Any]]:
    with server.client() as http:
        page = http.get(
            f"/api/admin/trials/{trial_id}/events",
            params={"after_tick": -1, "limit": 1000},
            headers=server.admin_headers,
        ).json()
    return [e["payload"] for e in page["events"]]


def test_a_trial_played_by_taps_on_the_touch_pad(browser: Browser, screens_server: LiveServer, shots: Path) -> None:
    context = _context(browser, PHONE)
    try:
        page = _page(context)
        start = _start_first_trial(
            page, f"{screens_server.base_url}/study/touch?PROLIFIC_PID=touch-{secrets.token_hex(4)}"
        )
        trial_id = page.evaluate("() => window.__steakhouse.trialId")
        assert_fits(page, touch=True)
        page.screenshot(path=str(shots / "touch-pad.png"))

        # Several taps within one tick are one input now and the latest one at the next tick:
        # the keyboard's rule.
        sent = page.evaluate(
            """() => new Promise((resolve) => {
                 const s = window.__steakhouse; const tick = s.lastFrame.tick; const before = s.inputsSent;
                 for (const a of ["left", "right", "stay"]) document.querySelector(`[data-testid=touch-${a}]`).click();
                 const now = s.inputsSent - before;
                 const wait = () => {
                   if (s.lastFrame.tick >= tick + 2) resolve([now, s.inputsSent - before]);
                   else setTimeout(wait, 10);
                 };
                 wait();
               })"""
        )
        assert sent == [1, 2], f"inputs sent in the tick and after it: {sent}"

        # Play the practice to its end by taps only: a step, then "use", round the kitchen.
        plan = ["down", "interact", "right", "interact", "up", "interact", "left", "interact", "stay"]
        tapped: list[str] = []
        last_tick = start["tick"]
        deadline = time.monotonic() + 60
        game = page.get_by_test_id("game")
        while game.count() and page.evaluate("() => window.__steakhouse.trialId") == trial_id:
            assert time.monotonic() < deadline, "the practice did not end"
            frame = page.evaluate("() => window.__steakhouse.lastFrame")
            if frame["status"] != "running":
                break
            if frame["tick"] > last_tick:
                action = plan[len(tapped) % len(plan)]
                try:
                    page.get_by_test_id(f"touch-{action}").tap(timeout=1000)
                except PlaywrightError:  # the round ended under the finger
                    break
                tapped.append(action)
                last_tick = frame["tick"]
            page.wait_for_timeout(20)
        assert len(tapped) >= 15, f"only {len(tapped)} taps in the practice"
        expect(page.get_by_test_id("start-trial")).to_be_visible(timeout=20_000)  # on to the next round
        assert page.js_errors == []  # type: ignore[attr-defined]
    finally:
        context.close()

    deadline = time.monotonic() + 15
    while not (events := _events(screens_server, trial_id)) or not events[-1].get("done"):
        assert time.monotonic() < deadline, "the practice's events were not all written"
        time.sleep(0.2)
    moves = [e["human_action"] for e in events if e["interrupt"]]
    assert set(moves) == {"up", "down", "left", "right", "stay", "interact"}, moves
    # The taps reached the server as direct moves, in the order tapped. The three quick taps were
    # two moves. The test taps once per frame it sees, but frames can reach a loaded browser in a
    # burst, so two taps may land within one server tick, where the latest wins (the keyboard's
    # rule): a tap may be replaced by the next one, never reordered or invented.
    assert moves[:2] == ["left", "stay"], moves
    assert _coalesced(tapped, moves[2:]), (moves, tapped)
    assert len(moves) - 2 >= 0.75 * len(tapped), (moves, tapped)


def _coalesced(tapped: list[str], moves: list[str]) -> bool:
    """Whether `moves` is `tapped` with some taps replaced by the one after them (the last tap
    may be missing too: the round can end before it is applied)."""
    i = 0
    for move in moves:
        while i < len(tapped) and tapped[i] != move:
            i += 1  # a tap replaced by a later one within the same tick
        if i == len(tapped):
            return False
        i += 1
    return True


def _admin(server: LiveServer, path: str) -> Any:
    with server.client() as http:
        response = http.get(path, headers=server.admin_headers)
        assert response.status_code == 200, response.text
        return response.json()


def _record(server: LiveServer, pid: str) -> dict[str, Any]:
    rows = _admin(server, "/api/admin/studies/slots/participants")
    return next(p for p in rows if p["external_ids"].get("PROLIFIC_PID") == pid)


def test_slow_connection_is_screened_out_without_taking_a_slot(
    browser: Browser, screens_server: LiveServer, shots: Path
) -> None:
    server = screens_server
    port = urlsplit(server.base_url).port
    assert port is not None
    slow_pid, next_pid = f"slow-{secrets.token_hex(4)}", f"next-{secrets.token_hex(4)}"
    fill = _admin(server, "/api/admin/studies/slots/counterbalance")
    counted = [o["counted"] for o in fill["orders"]]
    expected = min(range(len(counted)), key=lambda i: (counted[i], i))  # the order a new entry gets

    context = _context(browser, DESKTOP)
    try:
        page = _page(context)
        # Every byte from the server 200 ms late: the check's pings take over 200 ms.
        with slow_proxy("127.0.0.1", port, delay_s=0.2) as proxy:
            page.goto(f"{proxy.base_url}/study/slots?PROLIFIC_PID={slow_pid}", timeout=60_000)
            reason = page.get_by_test_id("check-reason-round_trip")
            expect(reason).to_be_visible(timeout=30_000)
            expect(reason).to_contain_text("150 ms or less")
            expect(reason).to_contain_text("How to fix it")
            expect(page.get_by_test_id("consent-accept")).to_have_count(0)
            page.screenshot(path=str(shots / "check-failed.png"))
            first = _record(server, slow_pid)
            assert first["status"] == "screened_out" and first["order_index"] is None and first["trials"] == []
            assert first["check_reason"].startswith("round_trip: median round trip")
            assert first["check_rtt_ms"] > 150
            # Trying again on the same slow line: still out, still no slot.
            page.get_by_test_id("check-retry").click()
            expect(page.get_by_test_id("browser-check")).to_be_visible()
            expect(page.get_by_test_id("check-failed")).to_be_visible(timeout=30_000)
        fill = _admin(server, "/api/admin/studies/slots/counterbalance")
        assert [o["counted"] for o in fill["orders"]] == counted, "the screened-out participant took a slot"

        # The next participant, on a good connection, gets the order the slow one would have had.
        other = _page(context)
        other.goto(f"{server.base_url}/study/slots?PROLIFIC_PID={next_pid}")
        other.get_by_test_id("consent-accept").click()
        expect(other.get_by_test_id("start-trial")).to_be_visible()
        assert _record(server, next_pid)["order_index"] == expected
        assert page.js_errors == [] and other.js_errors == []  # type: ignore[attr-defined]

        # The researcher's dashboard counts the screened out, on the list and the study page.
        admin = _page(context)
        admin.goto(f"{server.base_url}/admin")
        admin.get_by_test_id("admin-token").fill(server.admin_token)
        admin.get_by_test_id("admin-login").click()
        expect(admin.get_by_test_id("screened-out-slots")).to_have_text("1")
        admin.get_by_test_id("study-slots").click()
        expect(admin.get_by_test_id("screened-out-count")).to_have_attribute("data-count", "1")
        row = admin.locator(f"tr[data-participant='{first['participant_id']}']")
        expect(row).to_have_attribute("data-status", "screened_out")
        expect(row).to_contain_text("round_trip")
        admin.screenshot(path=str(shots / "dashboard-screened-out.png"), full_page=True)
    finally:
        context.close()

    with server.client() as http:
        text = http.get("/api/admin/studies/slots/export/participants.csv", headers=server.admin_headers).text
        studies = http.get("/api/admin/studies", headers=server.admin_headers).json()
    rows = {r["ext_PROLIFIC_PID"]: r for r in csv.DictReader(io.StringIO(text))}
    slow = rows[slow_pid]
    assert slow["status"] == "screened_out" and slow["order_index"] == "" and slow["check_attempts"] == "2"
    assert slow["check_reason"].startswith("round_trip:") and float(slow["check_rtt_ms"]) > 150
    assert slow["check_ua_family"] == "Chrome Headless" and slow["check_window_width"] == "1280"
    assert rows[next_pid]["check_result"] == "passed" and float(rows[next_pid]["check_rtt_ms"]) < 150
    assert next(s for s in studies if s["slug"] == "slots")["screened_out"] >= 1


def test_desktop_only_study_turns_a_phone_away_politely_before_consent(
    browser: Browser, screens_server: LiveServer, shots: Path
) -> None:
    phone = _context(browser, PHONE)
    try:
        page = _page(phone)
        page.goto(f"{screens_server.base_url}/study/desk?PROLIFIC_PID=desk-{secrets.token_hex(4)}")
        reason = page.get_by_test_id("check-reason-device")
        expect(reason).to_contain_text("laptop or desktop", timeout=20_000)
        expect(page.get_by_test_id("consent-accept")).to_have_count(0)
        expect(page.get_by_test_id("check-retry")).to_have_count(0)  # nothing to fix on a phone
        assert page.evaluate("document.scrollingElement.scrollWidth <= innerWidth")
        page.screenshot(path=str(shots / "check-desktop-only-phone.png"))
    finally:
        phone.close()
    desktop = _context(browser, DESKTOP)
    try:
        page = _page(desktop)
        page.goto(f"{screens_server.base_url}/study/desk?PROLIFIC_PID=desk-{secrets.token_hex(4)}")
        expect(page.get_by_test_id("consent-accept")).to_be_visible()
    finally:
        desktop.close()
