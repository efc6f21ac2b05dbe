"""The dashboard shows the domain facts the server sends and derives none itself: KB statuses
(the truth column), station timings and the trial's start come with the trial's data.

The API half checks the server's facts against the engine; the browser half serves the real
responses with the status names and timings altered on the way (Playwright routes) and checks
that the replay and the live view show the altered values, so a status computed in JavaScript
would fail it.
"""

from __future__ import annotations

import json
import secrets
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest
from playwright.sync_api import Browser, Page, Route, WebSocketRoute, expect
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.state import WorldState, initial_state
from steakhouse.perception.knowledge import world_dict
from websockets.sync.client import connect

from tests.server.wsclient import enter_and_consent, trial_ws
from tests.utils.server import LiveServer

pytestmark = pytest.mark.browser

RENAMED = "vacant-from-server"  # stands for "empty" in what the browser is served
TIMINGS = {"cook_time": 97, "chop_time": 93, "wash_time": 91}


@contextmanager
def playing(server: LiveServer, slug: str) -> Iterator[tuple[str, threading.Event]]:
    """A participant connected to their first trial (the trial runs while it is connected).
    Yields the trial id and an event set once 20 frames have arrived."""
    entry = enter_and_consent(server, slug, f"FACTS_{secrets.token_hex(4)}")
    trial_id = entry["trials"][0]["trial_id"]
    stop, warm = threading.Event(), threading.Event()

    def run() -> None:
        with connect(trial_ws(server, trial_id, entry["token"]), open_timeout=30) as ws:
            frames = 0
            while not stop.is_set():
                try:
                    message = json.loads(ws.recv(timeout=0.5))
                except TimeoutError:
                    continue
                frames += message.get("type") == "frame"
                if frames >= 20:
                    warm.set()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        yield trial_id, warm
    finally:
        stop.set()
        thread.join(timeout=10)


def _admin(server: LiveServer, path: str) -> Any:
    with server.client() as http:
        response = http.get(path, headers=server.admin_headers)
        assert response.status_code == 200, response.text
        return response.json()


def _rename(statuses: dict[str, str] | None) -> dict[str, str] | None:
    return None if statuses is None else {k: RENAMED if v == "empty" else v for k, v in statuses.items()}


def _login(page: Page, server: LiveServer) -> None:
    page.goto(f"{server.base_url}/admin")
    page.get_by_test_id("admin-token").fill(server.admin_token)
    page.get_by_test_id("admin-login").click()


def _alter_trial(route: Route) -> None:
    body = route.fetch().json()
    body["start"]["timings"] = TIMINGS
    body["start"]["truth"] = _rename(body["start"]["truth"])
    route.fulfill(json=body)


def _alter_events(route: Route) -> None:
    body = route.fetch().json()
    for event in body["events"]:
        event["truth"] = _rename(event["truth"])
    route.fulfill(json=body)


def test_the_server_sends_start_timings_and_truth_as_the_engine_computes_them(e2e_server: LiveServer) -> None:
    with playing(e2e_server, "e2enet") as (trial_id, warm):
        assert warm.wait(30)
    trial = _admin(e2e_server, f"/api/admin/trials/{trial_id}")
    layout = resolve_layout(trial["layout"])
    start = initial_state(layout)
    assert trial["start"]["state"] == start.to_dict()
    assert trial["start"]["truth"] == trial["start"]["kb"] == world_dict(layout, start)
    assert trial["start"]["timings"] == {
        "cook_time": layout.cook_time,
        "chop_time": layout.chop_time,
        "wash_time": layout.wash_time,
    }
    events = _admin(e2e_server, f"/api/admin/trials/{trial_id}/events?limit=10000")["events"]
    assert len(events) >= 10
    for event in events:
        assert event["truth"] == world_dict(layout, WorldState.from_dict(event["payload"]["state"]))
        # the stored KB gap is the count the dashboard shows: KB against this truth
        gap = sum(1 for k, v in event["truth"].items() if event["payload"]["kb"][k] != v)
        assert gap == event["payload"]["kb_gap"]


def test_the_replay_shows_the_status_names_timings_and_start_it_was_sent(
    e2e_server: LiveServer, browser: Browser
) -> None:
    with playing(e2e_server, "e2enet") as (trial_id, warm):
        assert warm.wait(30)
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    try:
        page = context.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        page.route(f"**/api/admin/trials/{trial_id}", _alter_trial)
        page.route(f"**/api/admin/trials/{trial_id}/events?**", _alter_events)
        _login(page, e2e_server)
        page.goto(f"{e2e_server.base_url}/admin#/replay/{trial_id}")
        expect(page.get_by_test_id("replay-tick")).to_contain_text("(start)")
        overlay = page.locator("aside.side-panel")
        expect(overlay).to_contain_text("cook 97 · chop 93 · wash 91")
        # Step 0: the truth column is the start the server sent (renamed), the KB its own copy
        # (not renamed), so every station shows as a KB gap the browser did not compute.
        table = page.get_by_test_id("kb-table")
        expect(table).to_contain_text(RENAMED)
        gap_text = page.get_by_test_id("kb-gap").inner_text()
        renamed_cells = table.locator("td", has_text=RENAMED).count()
        assert renamed_cells >= 1 and gap_text.startswith(f"KB gap: {renamed_cells} of")
        page.get_by_test_id("replay-forward").click()
        expect(page.get_by_test_id("replay-tick")).to_contain_text("step 1 of")
        expect(table).to_contain_text(RENAMED)  # a stored tick: the truth of its event
        assert errors == []
    finally:
        context.close()


def test_the_live_view_shows_the_truth_and_timings_it_was_sent(e2e_server: LiveServer, browser: Browser) -> None:
    with playing(e2e_server, "e2enet") as (trial_id, warm):
        assert warm.wait(30)
        context = browser.new_context(viewport={"width": 1280, "height": 800})
        try:
            page = context.new_page()
            page.route(f"**/api/admin/trials/{trial_id}", _alter_trial)

            def alter_frames(ws: WebSocketRoute) -> None:
                server = ws.connect_to_server()

                def forward(message: str | bytes) -> None:
                    data = json.loads(message)
                    if data.get("type") == "admin_frame":
                        data["truth"] = _rename(data["truth"])
                    ws.send(json.dumps(data))

                server.on_message(forward)

            page.route_web_socket(f"**/ws/admin/trials/{trial_id}**", alter_frames)
            _login(page, e2e_server)
            page.goto(f"{e2e_server.base_url}/admin#/live/{trial_id}")
            expect(page.get_by_test_id("live-status")).to_contain_text("watching · tick")
            expect(page.locator("aside.side-panel")).to_contain_text("cook 97 · chop 93 · wash 91")
            expect(page.get_by_test_id("kb-table")).to_contain_text(RENAMED)
        finally:
            context.close()
