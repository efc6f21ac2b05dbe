"""The browser check before consent over real HTTP and websockets: a failed check screens the
participant out without taking a counterbalancing slot, the next participant gets that order,
a retry that passes enrols; the figures are exported and counted on the dashboard."""

from __future__ import annotations

import asyncio
import csv
import io
import json
from typing import Any

import httpx
from websockets.asyncio.client import connect

from tests.utils.participants import assert_blind
from tests.utils.server import REPO, LiveServer

SLOW = [380.0, 410.0, 395.0, 420.0, 405.0, 399.0, 401.0, 430.0, 390.0, 401.0]
FAST = [3.0, 2.5, 4.0, 3.1, 2.9, 3.3, 2.7, 3.0, 3.2, 2.8]
CHROME_UA = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0.0.0 Safari/537.36"
FIREFOX_UA = "Mozilla/5.0 (X11; Linux x86_64; rv:133.0) Gecko/20100101 Firefox/133.0"


def check(
    http: httpx.Client, pid: str, *, rtt: list[float], width: int = 1280, height: int = 720, ua: str = CHROME_UA
) -> dict[str, Any]:
    response = http.post(
        "/api/studies/paper_2x2/checks",
        json={
            "external_ids": {"PROLIFIC_PID": pid},
            "window_width": width,
            "window_height": height,
            "rtt_ms": rtt,
            "webgl": None,
            "touch_only": False,
        },
        headers={"User-Agent": ua},
    )
    assert response.status_code == 200, response.text
    assert_blind(response)
    return response.json()


def admin_participant(http: httpx.Client, live: LiveServer, pid: str) -> dict[str, Any]:
    rows = http.get("/api/admin/studies/paper_2x2/participants", headers=live.admin_headers).json()
    return next(p for p in rows if p["external_ids"]["PROLIFIC_PID"] == pid)


def counted(http: httpx.Client, live: LiveServer) -> list[int]:
    fill = http.get("/api/admin/studies/paper_2x2/counterbalance", headers=live.admin_headers).json()
    return [order["counted"] for order in fill["orders"]]


def test_failed_check_takes_no_slot_and_a_passed_retry_enrols(live: LiveServer) -> None:
    with live.client() as http:
        requirements = http.get("/api/studies/paper_2x2").json()["requirements"]
        assert requirements == {
            "check": True,
            "min_window_width": 360,
            "min_window_height": 540,
            "max_round_trip_ms": 250.0,
            "pings": 10,
            "webgl": False,
            "desktop_only": False,
        }

        # Slow: screened out, told why and how to fix it, no order, no trials, no token.
        slow = check(http, "slow", rtt=SLOW)
        assert slow["passed"] is False and slow["entry"] is None
        assert [r["code"] for r in slow["reasons"]] == ["round_trip"]
        assert "401 ms" in slow["reasons"][0]["message"] and "250 ms" in slow["reasons"][0]["message"]
        assert "Wi-Fi" in slow["reasons"][0]["fix"]
        assert slow["rtt_ms"] == 401.0 and slow["ua_family"] == "Chrome"
        record = admin_participant(http, live, "slow")
        assert record["status"] == "screened_out"
        assert record["order_index"] is None and record["order"] == [] and record["trials"] == []
        assert record["check_result"] == "failed"
        assert record["check_reason"].startswith("round_trip: median round trip 401 ms > 250 ms")
        assert counted(http, live) == [0, 0, 0, 0]
        # The plain entry route does not let a screened-out participant in.
        refused = http.post("/api/studies/paper_2x2/participants", json={"external_ids": {"PROLIFIC_PID": "slow"}})
        assert refused.status_code == 409 and "browser check" in refused.json()["detail"]

        # A tiny window and no websocket at all: both reasons, each with its own fix.
        tiny = check(http, "tiny", rtt=[], width=300, height=420, ua=FIREFOX_UA)
        assert [r["code"] for r in tiny["reasons"]] == ["window_size", "round_trip"]
        assert "300 × 420" in tiny["reasons"][0]["message"] and "zoom out" in tiny["reasons"][0]["fix"]
        assert tiny["rtt_ms"] is None and tiny["ua_family"] == "Firefox"
        # A phone held sideways is told to turn it.
        sideways = check(http, "sideways", rtt=FAST, width=844, height=390)
        assert sideways["reasons"][0]["fix"].startswith("Turn your phone or tablet upright")

        # The next participant to pass gets the first order: the one "slow" would have had.
        fast = check(http, "fast", rtt=FAST)
        assert fast["passed"] is True and fast["reasons"] == []
        entry = fast["entry"]
        assert entry["resumed"] is False and len(entry["trials"]) == 5
        assert admin_participant(http, live, "fast")["order_index"] == 0
        assert counted(http, live) == [1, 0, 0, 0]
        auth = {"Authorization": f"Bearer {entry['token']}"}
        progress = http.get(f"/api/participants/{entry['participant_id']}", headers=auth).json()
        assert progress["next"]["step"] == "consent"

        # "slow" fixes the connection and retries: enrolled now, on the next free order.
        again = check(http, "slow", rtt=FAST)
        assert again["passed"] is True and again["entry"]["participant_id"] == record["participant_id"]
        assert len(again["entry"]["trials"]) == 5
        retried = admin_participant(http, live, "slow")
        assert retried["status"] == "consent_pending" and retried["order_index"] == 1
        assert retried["check_result"] == "passed" and retried["check_reason"] is None
        assert counted(http, live) == [1, 1, 0, 0]
        # Checking again after entering only resumes (a new token, the same trials).
        resumed = check(http, "fast", rtt=FAST)
        assert resumed["entry"]["resumed"] is True
        assert [t["trial_id"] for t in resumed["entry"]["trials"]] == [t["trial_id"] for t in entry["trials"]]
        assert counted(http, live) == [1, 1, 0, 0]

        summary = next(
            s for s in http.get("/api/admin/studies", headers=live.admin_headers).json() if s["slug"] == "paper_2x2"
        )
        assert summary["screened_out"] == 2  # tiny, sideways
        text = http.get("/api/admin/studies/paper_2x2/export/participants.csv", headers=live.admin_headers).text
        codebook = http.get("/api/admin/studies/paper_2x2/export/codebook.md", headers=live.admin_headers).text

    rows = {row["ext_PROLIFIC_PID"]: row for row in csv.DictReader(io.StringIO(text))}
    assert rows["tiny"]["status"] == "screened_out" and rows["tiny"]["order_index"] == ""
    assert rows["tiny"]["check_reason"].startswith("window_size: window 300x420 < 360x540; round_trip:")
    assert rows["tiny"]["check_ua_family"] == "Firefox" and rows["tiny"]["check_rtt_ms"] == ""
    assert rows["slow"]["check_attempts"] == "2" and rows["slow"]["check_result"] == "passed"
    assert float(rows["fast"]["check_rtt_ms"]) == 3.0
    assert (rows["fast"]["check_window_width"], rows["fast"]["check_window_height"]) == ("1280", "720")
    for column in ("check_result", "check_reason", "check_rtt_ms", "check_ua_family", "screened_out"):
        assert column in codebook


def test_check_body_is_bounded_and_the_id_required(live: LiveServer) -> None:
    with live.client() as http:
        base = {"external_ids": {"PROLIFIC_PID": "x"}, "window_width": 1280, "window_height": 720}
        too_many = http.post("/api/studies/paper_2x2/checks", json={**base, "rtt_ms": [1.0] * 21})
        assert too_many.status_code == 422
        negative = http.post("/api/studies/paper_2x2/checks", json={**base, "rtt_ms": [-1.0]})
        assert negative.status_code == 422
        stray = http.post("/api/studies/paper_2x2/checks", json={**base, "rtt_ms": [], "passed": True})
        assert stray.status_code == 422
        nobody = http.post("/api/studies/paper_2x2/checks", json={**base, "external_ids": {}, "rtt_ms": [1.0]})
        assert nobody.status_code == 422
        missing = http.post("/api/studies/nope/checks", json={**base, "rtt_ms": [1.0]})
        assert missing.status_code == 404


def test_check_socket_answers_pings_with_their_seq_and_refuses_anything_else(live: LiveServer) -> None:
    async def talk() -> list[dict[str, Any]]:
        async with connect(live.ws_url("/ws/check"), open_timeout=30) as ws:
            replies = []
            for message in (
                '{"type": "ping", "seq": 1}',
                '{"type": "ping", "seq": 2}',
                "not json",
                '{"type": "subtask"}',
                "x" * 500,
            ):
                await ws.send(message)
                replies.append(json.loads(await asyncio.wait_for(ws.recv(), 10)))
            return replies

    replies = asyncio.run(talk())
    assert replies[:2] == [{"type": "pong", "seq": 1}, {"type": "pong", "seq": 2}]
    assert [r["type"] for r in replies[2:]] == ["error"] * 3
    assert [r["code"] for r in replies[2:]] == ["bad_json", "bad_type", "too_long"]


def test_switching_the_check_off_lets_a_screened_out_participant_enter(live: LiveServer) -> None:
    demo = (REPO / "studies" / "demo.toml").read_text(encoding="utf-8")
    with live.client() as http:
        body = {"external_ids": {"participant": "gate"}, "window_width": 1280, "window_height": 720}
        out = http.post("/api/studies/demo/checks", json={**body, "rtt_ms": SLOW})
        assert out.status_code == 200 and out.json()["passed"] is False
        entry = {"external_ids": {"participant": "gate"}}
        assert http.post("/api/studies/demo/participants", json=entry).status_code == 409
        rows = http.get("/api/admin/studies/demo/participants", headers=live.admin_headers).json()
        screened = next(p for p in rows if p["external_ids"] == {"participant": "gate"})
        assert screened["status"] == "screened_out"
        off = demo + "\n[requirements]\ncheck = false\n"
        assert http.put("/api/admin/studies/demo", headers=live.admin_headers, json={"toml": off}).status_code == 200
        requirements = http.get("/api/studies/demo").json()["requirements"]
        assert requirements["check"] is False
        entered = http.post("/api/studies/demo/participants", json=entry)
        assert entered.status_code == 201, entered.text
        assert entered.json()["participant_id"] == screened["participant_id"]
        assert len(entered.json()["trials"]) == 3
        # With the check off, a slow connection passes whatever the figures.
        slow = http.post(
            "/api/studies/demo/checks", json={**body, "external_ids": {"participant": "late"}, "rtt_ms": SLOW}
        )
        assert slow.json()["passed"] is True and slow.json()["entry"]["trials"]
