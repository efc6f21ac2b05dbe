"""Browser tests: a real `steakhouse serve` and real headless Chromium (Playwright, sync API).

`e2e_server` runs a short study `e2e` (practice + one fov_aware trial, one questionnaire) and a
long one-trial study `e2enet` at 25 Hz on a fresh SQLite database, once per test module.
`browser` is one Chromium per session (/usr/bin/chromium; `playwright install` is not used).
Without Chromium the tests skip, unless STEAKHOUSE_REQUIRE_BROWSER=1 (CI), where they fail.
Screenshots go to test-artifacts/e2e/.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from tests.utils.server import LiveServer, live_server

CHROMIUM = Path(os.environ.get("STEAKHOUSE_CHROMIUM", "/usr/bin/chromium"))
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
# Software WebGL: SwiftShader through ANGLE (the GPU process must run, so no --disable-gpu).
# The page itself is composited in software: composited through SwiftShader too, every frame of
# the whole page costs the GPU process more than the 3D view does (measured: 7 fps against 32
# for the same scene on the loaded development machine); a real browser composites on its GPU.
GL_ARGS = [a for a in CHROMIUM_ARGS if a != "--disable-gpu"] + [
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu-compositing",
]
TICK_HZ = 25.0
E2E_STUDY = """
slug = "e2e"
title = "Steakhouse end-to-end test"
tick_hz = 4.0
fov_degrees = 120
kb_delay = 3
horizon = 300
disconnect_grace_s = 60
consent = "You are taking part in an automated browser test of the Steakhouse platform."
instructions = "Pick tasks with the buttons; the robot helps. You only see what is in front of you."

[practice]
layout = "practice"
planner = "greedy"
horizon = 90

[factors]
planner = ["fov_aware"]
layout = ["u_shaped_1"]

[questionnaire]
preset = "none"

[[questionnaire.items]]
id = "teamwork"
prompt = "The robot was a good teammate."
min = 1
max = 5
anchors = ["Not at all", "Very much"]

[[questionnaire.items]]
id = "comment"
prompt = "Anything else?"
kind = "text"
required = false

[completion]
code = "E2E-COMPLETE-42"
"""
COMPLETION_CODE = "E2E-COMPLETE-42"
# For the network tests: one long trial (80 s at 25 Hz), so an outage of several seconds is
# still in the middle of it. (The server plays on while the socket looks alive.)
E2E_NET_STUDY = """
slug = "e2enet"
title = "Steakhouse network test"
horizon = 2000
disconnect_grace_s = 60
consent = "Network test."
instructions = "Network test."

[factors]
planner = ["greedy"]
layout = ["island_1"]

[questionnaire]
preset = "none"

[completion]
code = "E2E-NET-DONE"
"""


def _require_chromium() -> None:
    if CHROMIUM.exists():
        return
    message = f"headless Chromium not found at {CHROMIUM}"
    if os.environ.get("STEAKHOUSE_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{message} (STEAKHOUSE_REQUIRE_BROWSER=1)")
    pytest.skip(message)


def _launched(args: list[str]) -> Iterator[object]:
    _require_chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(CHROMIUM), args=args)
        try:
            yield chromium
        finally:
            chromium.close()


# Module scope, not session: Playwright's sync API keeps an asyncio loop running in the main
# thread while it is open, and later tests that call asyncio.run() would then fail.
@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    yield from _launched(CHROMIUM_ARGS)


@pytest.fixture(scope="module")
def gl_browser() -> Iterator[object]:
    """Chromium with software WebGL (SwiftShader), for the first-person view."""
    yield from _launched(GL_ARGS)


@contextmanager
def serve_studies(root: Path, studies: dict[str, str], *, tick_hz: float) -> Iterator[LiveServer]:
    """A real server on a fresh SQLite file under `root`, loading only `studies` (slug -> TOML)."""
    _require_chromium()  # no point starting a server the tests cannot use
    folder = root / "studies"
    folder.mkdir()
    for slug, text in studies.items():
        (folder / f"{slug}.toml").write_text(text, encoding="utf-8")
    with live_server(f"sqlite:///{root / 'steakhouse.db'}", studies_dir=folder, tick_hz=tick_hz) as server:
        yield server


@pytest.fixture(scope="module")
def e2e_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    studies = {"e2e": E2E_STUDY, "e2enet": E2E_NET_STUDY}
    with serve_studies(tmp_path_factory.mktemp("e2e"), studies, tick_hz=TICK_HZ) as server:
        yield server


def watch_csp(page: object) -> list[str]:
    """Content-Security-Policy violations on this page, as Chromium reports them on the console."""
    violations: list[str] = []

    def on_console(message: object) -> None:
        text = message.text  # type: ignore[attr-defined]
        if "Content Security Policy" in text or "Content-Security-Policy" in text:
            violations.append(text)

    page.on("console", on_console)  # type: ignore[attr-defined]
    return violations


@contextmanager
def new_page(browser: object) -> Iterator[object]:
    """A fresh browser context at 1280x720 (the smallest size the study supports); the page's
    uncaught errors collect in `page.js_errors`, CSP violations in `page.csp_violations`."""
    context = browser.new_context(viewport={"width": 1280, "height": 720})  # type: ignore[attr-defined]
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.js_errors = errors  # type: ignore[attr-defined]
    page.csp_violations = watch_csp(page)  # type: ignore[attr-defined]
    try:
        yield page
    finally:
        context.close()


@pytest.fixture
def page(browser: object) -> Iterator[object]:
    with new_page(browser) as page:
        yield page


@pytest.fixture
def gl_page(gl_browser: object) -> Iterator[object]:
    with new_page(gl_browser) as page:
        yield page


@pytest.fixture(scope="session")
def shots(artifacts_dir: Path) -> Path:
    path = artifacts_dir / "e2e"
    path.mkdir(parents=True, exist_ok=True)
    return path
