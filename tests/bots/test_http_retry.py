"""A model participant told "not now" (429 from the entry rate limit, 503 while the database is
down) waits the server's Retry-After and asks again, as a patient person at a browser would,
instead of giving up: against a real server whose entry bucket holds one participant."""

from __future__ import annotations

import asyncio
from pathlib import Path

import httpx
import pytest
from steakhouse.bots.participant import HTTP_RETRY_DEFAULT_S, BotReport, ModelParticipant, retry_after_s

from tests.utils.db import fresh_database
from tests.utils.server import live_server
from tests.utils.studies import one_trial_study

SHORT_STUDY = one_trial_study("short").replace("horizon = 100000", "horizon = 12")


def test_bots_refused_at_entry_wait_retry_after_and_finish(tmp_path: Path) -> None:
    studies = tmp_path / "studies"
    studies.mkdir()
    (studies / "short.toml").write_text(SHORT_STUDY, encoding="utf-8")
    env = {"STEAKHOUSE_ENTRY_RATE_PER_S": "1", "STEAKHOUSE_ENTRY_BURST": "1"}
    with (
        fresh_database("sqlite", tmp_path) as url,
        live_server(url, studies_dir=studies, tick_hz=30, env=env) as live,
    ):
        bots = [ModelParticipant(live.base_url, "short", f"retry-{k}", seed=k) for k in range(3)]

        async def everyone() -> list[BotReport]:
            return await asyncio.gather(*(bot.run() for bot in bots))

        reports = asyncio.run(everyone())
    assert [r.error for r in reports] == [None, None, None]
    assert [r.completion_code for r in reports] == ["SHORT-OK"] * 3
    # One token a second for three entries at once: two of them were told to wait, at least once.
    assert sum(r.http_retries for r in reports) >= 2


def test_retry_after_reads_seconds_and_falls_back_on_anything_else() -> None:
    def answer(value: str | None) -> httpx.Response:
        return httpx.Response(429, headers={} if value is None else {"Retry-After": value})

    assert retry_after_s(answer("3")) == 3.0
    assert retry_after_s(answer("0.5")) == 0.5
    assert retry_after_s(answer("-2")) == 0.0
    assert retry_after_s(answer(None)) == HTTP_RETRY_DEFAULT_S
    assert retry_after_s(answer("Wed, 21 Oct 2026 07:28:00 GMT")) == HTTP_RETRY_DEFAULT_S


def test_a_connection_the_server_closed_under_a_request_is_sent_again() -> None:
    """The server's keep-alive timeout can close a pooled connection just as the bot reuses it
    ("Server disconnected without sending a response"): the request goes again, a few times."""
    calls: list[int] = []

    def handler(request: httpx.Request) -> httpx.Response:
        calls.append(1)
        if len(calls) <= 2:
            raise httpx.RemoteProtocolError("Server disconnected without sending a response.", request=request)
        return httpx.Response(200, json={"ok": True})

    async def once() -> tuple[int, BotReport]:
        bot = ModelParticipant("http://test", "short", "drop-1")
        report = BotReport(name="drop-1")
        async with httpx.AsyncClient(base_url="http://test", transport=httpx.MockTransport(handler)) as http:
            response = await bot._request(http, report, "GET", "/api/participants/p")
        return response.status_code, report

    status, report = asyncio.run(once())
    assert status == 200 and len(calls) == 3 and report.http_retries == 2

    def always_drops(request: httpx.Request) -> httpx.Response:
        raise httpx.RemoteProtocolError("gone", request=request)

    async def never() -> None:
        bot = ModelParticipant("http://test", "short", "drop-2")
        async with httpx.AsyncClient(base_url="http://test", transport=httpx.MockTransport(always_drops)) as http:
            await bot._request(http, BotReport(name="drop-2"), "GET", "/x")

    with pytest.raises(httpx.RemoteProtocolError):
        asyncio.run(never())
