"""No request stalls the tick loop: while a trial streams frames at 20 Hz to a real websocket
client, 10 MB bodies (declared and chunked), a 1 MiB study upload (the largest body any route
parses) and 200 KB of headers hit the same server; the largest gap between frames stays under
250 ms (the attack measured 4.85 s)."""

from __future__ import annotations

import asyncio
import json
import multiprocessing
import socket
import time
from collections.abc import Iterator
from multiprocessing.queues import Queue
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest

from tests.server.wsclient import enter_and_consent, open_socket, recv_type, trial_ws
from tests.utils.db import fresh_database
from tests.utils.server import LiveServer, live_server
from tests.utils.studies import one_trial_study, studies_dir

TICK_HZ = 20.0
MAX_GAP_S = 0.25
TEN_MB = 10 * 1024 * 1024


@pytest.fixture
def server(tmp_path: Path) -> Iterator[LiveServer]:
    studies = studies_dir(tmp_path, stall=one_trial_study("stall"))
    with fresh_database("sqlite", tmp_path) as url, live_server(url, studies_dir=studies, tick_hz=TICK_HZ) as live:
        yield live


def _chunks(total: int) -> Iterator[bytes]:
    yield b'{"external_ids": {"participant": "big"}, "pad": "'
    for _ in range(total // 65536):
        yield b"x" * 65536
    yield b'"}'


def _big_upload_config() -> bytes:
    """Just under the 1 MiB upload limit, as many small JSON objects (the costliest to parse)."""
    rows = [{"id": f"item_{k}", "prompt": "p", "min": 1, "max": 5} for k in range(15_000)]
    body = json.dumps({"config": {"slug": "huge", "questionnaire": {"items": rows}}}).encode()
    assert 512 * 1024 < len(body) < 1024 * 1024, len(body)
    return body


def _attack(base_url: str, admin_token: str, results: Queue) -> None:
    """The big requests, one after another, in a process of their own (so that building and
    sending 10 MB cannot delay the frame reader here); puts how each was answered."""
    log: list[str] = []
    admin_headers = {"Authorization": f"Bearer {admin_token}"}
    with httpx.Client(base_url=base_url, timeout=60.0) as http:
        declared = http.post(
            "/api/studies/stall/participants",
            content=b"{" + b" " * TEN_MB + b"}",
            headers={"Content-Type": "application/json"},
        )
        log.append(f"declared 10 MB: {declared.status_code}")
        try:
            chunked = http.post(
                "/api/studies/stall/participants", content=_chunks(TEN_MB), headers={"Content-Type": "application/json"}
            )
            log.append(f"chunked 10 MB: {chunked.status_code}")
        except httpx.TransportError as exc:  # closed while the client was still writing
            log.append(f"chunked 10 MB: connection closed ({type(exc).__name__})")
        for _ in range(3):
            upload = http.put(
                "/api/admin/studies/huge",
                content=_big_upload_config(),
                headers={**admin_headers, "Content-Type": "application/json"},
            )
            log.append(f"1 MiB upload: {upload.status_code}")
    address = urlsplit(base_url)
    with socket.create_connection((address.hostname, address.port), timeout=10) as sock:
        sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + b"x" * 200_000 + b"\r\n\r\n")
        log.append(f"200 KB headers: {sock.recv(64)[:12]!r}")
    results.put(log)


def test_big_requests_do_not_stall_a_running_trial(server: LiveServer) -> None:
    entry = enter_and_consent(server, "stall", "stall-1")
    trial = entry["trials"][0]["trial_id"]
    spawn = multiprocessing.get_context("spawn")
    results: Queue = spawn.Queue()

    async def watch() -> tuple[float, int]:
        ws = await open_socket(trial_ws(server, trial, entry["token"]))
        for _ in range(10):  # settle: the trial is loaded and ticking
            await recv_type(ws, "frame")
        attacker = spawn.Process(target=_attack, args=(server.base_url, server.admin_token, results))
        attacker.start()
        last, gap, frames = time.monotonic(), 0.0, 0
        end = time.monotonic() + 3.0
        while attacker.is_alive() or time.monotonic() < end:
            await recv_type(ws, "frame")
            now = time.monotonic()
            gap, last, frames = max(gap, now - last), now, frames + 1
        await ws.close()
        attacker.join()
        return gap, frames

    gap, frames = asyncio.run(watch())
    log = results.get(timeout=10)
    assert log == [
        "declared 10 MB: 413",
        log[1] if log[1].startswith("chunked 10 MB: connection closed") else "chunked 10 MB: 413",
        "1 MiB upload: 422",
        "1 MiB upload: 422",
        "1 MiB upload: 422",
        "200 KB headers: b'HTTP/1.1 400'",
    ], log
    assert frames >= 40
    assert gap < MAX_GAP_S, f"largest frame gap {gap * 1000:.0f} ms"
