"""The researcher's study page in real Chromium: the participants table (status, order,
progress, last seen, the browser check's figures) with an Exclude button that asks for a
reason; the participant link shown as a template instead of a link that would enrol the
researcher; and a pilot that cannot run says why at once."""

from __future__ import annotations

import secrets
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.e2e.conftest import E2E_STUDY
from tests.server.wsclient import enter_and_consent
from tests.utils.server import LiveServer

pytestmark = pytest.mark.browser
DOCS_IMG = Path(__file__).resolve().parents[2] / "docs" / "img"


def _login(page: Page, server: LiveServer, path: str) -> None:
    page.goto(f"{server.base_url}/admin")
    page.get_by_test_id("admin-token").fill(server.admin_token)
    page.get_by_test_id("admin-login").click()
    expect(page.get_by_test_id("study-e2e")).to_be_visible()
    page.goto(f"{server.base_url}/admin{path}")


def test_participants_table_and_exclusion(e2e_server: LiveServer, page: Page, shots: Path) -> None:
    pid = f"dash-{secrets.token_hex(4)}"
    entry = enter_and_consent(e2e_server, "e2e", pid)
    _login(page, e2e_server, "#/study/e2e")
    table = page.get_by_test_id("participants-table")
    row = table.get_by_test_id(f"participant-{entry['participant_id']}")
    expect(row).to_be_visible()
    expect(table.locator("th")).to_contain_text(["Last seen", "Browser check"])
    expect(row.get_by_test_id("last-seen")).not_to_have_text("–")
    # The recruitment link is a template to copy, not a link that would enrol whoever clicks it.
    link = page.get_by_test_id("participant-link")
    expect(link).to_contain_text("/study/e2e?PROLIFIC_PID={{%PROLIFIC_PID%}}")
    assert link.locator("a").count() == 0
    page.get_by_test_id("participants-table").screenshot(path=str(shots / "participants_table.png"))

    row.get_by_test_id("exclude-open").click()
    row.get_by_test_id("exclude-confirm").click()
    expect(row).to_contain_text("a reason is needed")
    row.get_by_test_id("exclude-reason").fill("failed the attention check")
    row.get_by_test_id("exclude-confirm").click()
    excluded = page.get_by_test_id(f"participant-{entry['participant_id']}")
    expect(excluded.get_by_test_id("exclusion-reason")).to_have_text("failed the attention check")
    with e2e_server.client() as http:
        rows = http.get("/api/admin/studies/e2e/participants", headers=e2e_server.admin_headers).json()
    mine = next(p for p in rows if p["participant_id"] == entry["participant_id"])
    assert mine["excluded"] and mine["exclusion_reason"] == "failed the attention check"
    assert not page.js_errors  # type: ignore[attr-defined]


def test_a_pilot_that_cannot_run_says_why(e2e_server: LiveServer, page: Page, shots: Path) -> None:
    # A config loaded from the dashboard lives in the database only; the pilot's own server
    # reads the studies folder, so the pilot is refused before it starts, with that reason.
    pasted = E2E_STUDY.replace('slug = "e2e"', 'slug = "pasted"')
    with e2e_server.client() as http:
        put = http.put("/api/admin/studies/pasted", json={"toml": pasted}, headers=e2e_server.admin_headers)
        assert put.status_code in (200, 201), put.text
    _login(page, e2e_server, "#/study/pasted")
    page.get_by_test_id("pilot-run").click()
    status = page.get_by_test_id("pilot-status")
    expect(status).to_contain_text("Cannot run a pilot: study 'pasted' is not in")
    assert status.get_attribute("data-kind") == "error"
    expect(page.get_by_test_id("pilot-run")).to_be_enabled()
    page.get_by_test_id("pilot").screenshot(path=str(shots / "pilot_error.png"))


def test_missing_study_page_is_styled_and_offers_a_way_on(e2e_server: LiveServer, page: Page) -> None:
    response = page.goto(f"{e2e_server.base_url}/study/no-such-study?PROLIFIC_PID=x")
    assert response is not None and response.status == 404
    card = page.get_by_test_id("not-found")
    expect(card).to_contain_text("There is no study called 'no-such-study'")
    expect(card).to_contain_text("return to the recruitment page")
    # The app's stylesheet applies (a card, not a bare page) and the retry link reloads the link.
    assert card.evaluate("el => getComputedStyle(el).borderRadius") == "8px"
    retry = page.get_by_test_id("not-found-retry")
    expect(retry).to_be_visible()
    retry.click()
    expect(page.get_by_test_id("not-found")).to_be_visible()
    assert "PROLIFIC_PID=x" in page.url
