"""The pages under their strict Content-Security-Policy in real Chromium (issue 25, item 7):
the participant's path into a running game and the researcher's dashboard raise no CSP
violation, and a participant id written as markup stays text in the dashboard."""

from __future__ import annotations

import secrets
import time

import pytest
from playwright.sync_api import Browser, Page, expect

from tests.e2e.conftest import new_page
from tests.e2e.player import wait_for_game
from tests.utils.server import LiveServer

pytestmark = pytest.mark.browser

MARKUP_ID = '<img src=x onerror="window.__pwned=1">'


def _csp_header(page: Page, url: str) -> str:
    response = page.goto(url)
    assert response is not None
    return response.headers["content-security-policy"]


def test_participant_pages_and_game_raise_no_csp_violation(e2e_server: LiveServer, page: Page) -> None:
    csp = _csp_header(page, f"{e2e_server.base_url}/study/e2e?PROLIFIC_PID=csp-{secrets.token_hex(4)}")
    assert "script-src 'self'" in csp and "frame-ancestors 'none'" in csp
    page.get_by_test_id("consent-accept").click()
    page.get_by_test_id("start-trial").click()
    expect(page.get_by_test_id("game-canvas")).to_be_visible()
    wait_for_game(page, min_tick=5)
    assert page.csp_violations == []  # type: ignore[attr-defined]
    assert page.js_errors == []  # type: ignore[attr-defined]


def test_dashboard_raises_no_csp_violation_and_shows_markup_ids_as_text(
    e2e_server: LiveServer, browser: Browser
) -> None:
    with e2e_server.client() as http:
        entered = http.post("/api/studies/e2e/participants", json={"external_ids": {"PROLIFIC_PID": MARKUP_ID}})
        assert entered.status_code == 201, entered.text
    with new_page(browser) as admin:
        _csp_header(admin, f"{e2e_server.base_url}/admin")
        admin.get_by_test_id("admin-token").fill(e2e_server.admin_token)
        admin.get_by_test_id("admin-login").click()
        admin.get_by_test_id("study-e2e").click()
        table = admin.get_by_test_id("participants-table")
        expect(table).to_contain_text(MARKUP_ID)
        assert admin.evaluate("() => window.__pwned") is None
        assert admin.locator("img[src=x]").count() == 0
        assert admin.csp_violations == []  # type: ignore[attr-defined]
        assert admin.js_errors == []  # type: ignore[attr-defined]


def test_an_inline_script_would_be_blocked(e2e_server: LiveServer, page: Page) -> None:
    # The checks above mean something: the same listener sees a violation when one happens.
    page.goto(f"{e2e_server.base_url}/admin")
    inject = "() => { const s = document.createElement('script'); s.textContent = 'window.__ran = 1'; "
    page.evaluate(inject + "document.head.append(s); }")
    violations: list[str] = page.csp_violations  # type: ignore[attr-defined]
    deadline = time.monotonic() + 10
    while not violations and time.monotonic() < deadline:
        page.wait_for_timeout(50)  # lets Playwright deliver the console events
    assert page.evaluate("() => window.__ran") is None
    assert any("script" in v.lower() for v in violations), violations
