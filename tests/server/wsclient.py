"""A small websocket test client over the real protocol, and admin API readers."""

from __future__ import annotations

import asyncio
import json
from typing import Any

import httpx
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed

from tests.utils.server import LiveServer


def enter_and_consent(live: LiveServer, slug: str, pid: str) -> dict[str, Any]:
    """Enter a study as PROLIFIC_PID=pid and consent; returns the entry body."""
    with live.client() as http:
        response = http.post(f"/api/studies/{slug}/participants", json={"external_ids": {"PROLIFIC_PID": pid}})
        assert response.status_code == 201, response.text
        entry = response.json()
        consent = http.post(
            f"/api/participants/{entry['participant_id']}/consent",
            headers={"Authorization": f"Bearer {entry['token']}"},
        )
        assert consent.status_code == 200, consent.text
    return entry


def trial_ws(live: LiveServer, trial_id: str, token: str | None) -> str:
    query = f"?token={token}" if token is not None else ""
    return live.ws_url(f"/ws/trials/{trial_id}{query}")


async def open_socket(url: str) -> ClientConnection:
    return await connect(url, open_timeout=30, max_size=2**24)


async def recv(ws: ClientConnection, timeout: float = 10.0) -> dict[str, Any]:
    return json.loads(await asyncio.wait_for(ws.recv(), timeout))


async def recv_type(ws: ClientConnection, kind: str, timeout: float = 10.0) -> dict[str, Any]:
    """The next message of this type (frames and others in between are skipped)."""
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    while True:
        message = await recv(ws, max(0.01, end - loop.time()))
        if message.get("type") == kind:
            return message


async def frame_at_least(ws: ClientConnection, tick: int, timeout: float = 20.0) -> dict[str, Any]:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    while True:
        message = await recv_type(ws, "frame", max(0.01, end - loop.time()))
        if message["tick"] >= tick:
            return message


async def closed(ws: ClientConnection, timeout: float = 10.0) -> tuple[int | None, list[dict[str, Any]]]:
    """Read until the server closes; returns the close code and the messages before it."""
    seen: list[dict[str, Any]] = []
    try:
        while True:
            seen.append(await recv(ws, timeout))
    except ConnectionClosed:
        return ws.close_code, seen


def admin_trial(live: LiveServer, trial_id: str) -> dict[str, Any]:
    with live.client() as http:
        response = http.get(f"/api/admin/trials/{trial_id}", headers=live.admin_headers)
        assert response.status_code == 200, response.text
        return response.json()


def stored_events(live: LiveServer, trial_id: str) -> list[dict[str, Any]]:
    """Every stored event row's payload, in tick order (all pages)."""
    rows: list[dict[str, Any]] = []
    after = -1
    with httpx.Client(base_url=live.base_url, timeout=30.0) as http:
        while True:
            response = http.get(
                f"/api/admin/trials/{trial_id}/events",
                params={"after_tick": after, "limit": 10_000},
                headers=live.admin_headers,
            )
            assert response.status_code == 200, response.text
            page = response.json()
            for event in page["events"]:
                assert event["payload"]["tick"] == event["tick"]
                rows.append(event["payload"])
            if page["next_after_tick"] is None:
                return rows
            after = page["next_after_tick"]
