"""A websocket fuzz against live trials: a few thousand malformed messages (random text, broken
and mistyped JSON, deep nesting, oversized, binary frames, invalid UTF-8, frames over the size
limit). The server answers each with an `error` (or closes that one socket for a protocol
violation), never fails, the trials keep running, and valid messages work afterwards.

Seeded, so a failure replays; paced just under the per-socket input rate, so the messages reach
the parser rather than the rate limiter. At 5 Hz: the greedy robot alone would finish the
kitchen's orders (and so end the trial) in a minute at 20 Hz.
"""

from __future__ import annotations

import asyncio
import json
import random
import secrets
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from websockets.asyncio.client import ClientConnection
from websockets.exceptions import ConnectionClosed

from tests.server.wsclient import admin_trial, enter_and_consent, open_socket, recv, recv_type, trial_ws
from tests.utils.db import fresh_database
from tests.utils.server import LiveServer, live_server
from tests.utils.studies import one_trial_study, studies_dir

TICK_HZ = 5.0
SOCKETS = 6
MESSAGES_PER_SOCKET = 500  # 3000 in all, plus the socket-closing ones
PACE_S = 1 / 25  # the server lets a socket send 30 a second
WS_MAX_SIZE = 64 * 1024  # cli/serve.py: larger frames close the socket (1009)
# Every refusal the server may answer with; anything else (an internal error) fails the test.
REFUSALS = {
    "malformed",
    "unknown_type",
    "invalid_message",
    "unknown_subtask",
    "unknown_action",
    "subtask_unavailable",
    "too_large",
    "rate_limited",
}
JSON_VALUES: list[Any] = [None, True, False, 0, -1, 2**70, 1.5, 1e308, "", "x" * 70, [], [1, [2]], {}, {"a": {}}]


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    root = tmp_path_factory.mktemp("fuzz")
    studies = studies_dir(root, fuzz=one_trial_study("fuzz", extra="disconnect_grace_s = 30"))
    with fresh_database("sqlite", Path(root)) as url, live_server(url, studies_dir=studies, tick_hz=TICK_HZ) as live:
        yield live


def _text(rng: random.Random, size: int) -> str:
    # Any code point but the surrogates (a Python str holding one cannot be sent as UTF-8).
    return "".join(
        chr(rng.choice([rng.randrange(0x20, 0x7F), rng.randrange(0xA0, 0xD800), rng.randrange(0xE000, 0x110000)]))
        for _ in range(size)
    )


def _broken_json(rng: random.Random) -> str:
    valid = json.dumps({"type": rng.choice(["subtask", "interrupt", "ping"]), "name": "pickup_meat"})
    cut = rng.randrange(len(valid))
    return rng.choice([valid[:cut], valid[:cut] + _text(rng, 3) + valid[cut:], valid.replace('"', "'"), valid + "}"])


def _mistyped(rng: random.Random) -> str:
    value = rng.choice(JSON_VALUES)
    return json.dumps(
        rng.choice(
            [
                {"type": value},
                {"type": "subtask", "name": value},
                {"type": "interrupt", "action": value},
                {"type": "ping", rng.choice(["x", "type2", ""]): value},
                {"type": "subtask", "name": _text(rng, rng.randrange(1, 80))},
                {"type": "interrupt", "action": _text(rng, rng.randrange(1, 20))},
                {"name": "pickup_meat"},
                value,
                [{"type": "ping"}],
            ]
        )
    )


def _deep(rng: random.Random) -> str:
    """Nesting deep enough to trouble a recursive parser (and unclosed, or too long)."""
    return rng.choice(["[", '{"a":']) * rng.randrange(100, 2000)


MAKERS: list[Callable[[random.Random], str | bytes]] = [
    lambda rng: _text(rng, rng.randrange(0, 200)),
    _broken_json,
    _mistyped,
    _mistyped,
    _deep,
    lambda rng: '{"type":"ping","pad":"' + "x" * rng.randrange(4096, WS_MAX_SIZE // 2) + '"}',  # too_large
    lambda rng: rng.randbytes(rng.randrange(0, 300)),  # a binary frame
]


async def _reader(ws: ClientConnection, codes: Counter[str], frames: list[dict[str, Any]]) -> None:
    try:
        while True:
            message = json.loads(await ws.recv())
            if message["type"] == "error":
                codes[message["code"]] += 1
            elif message["type"] == "frame":
                frames.append(message)
    except ConnectionClosed:
        return


async def _fuzz_socket(live: LiveServer, seed: int) -> tuple[Counter[str], list[int]]:
    """One participant's socket: the malformed messages, then the socket-closing ones (each on a
    fresh socket), then a valid subtask that must be applied. Returns the error codes seen and
    the close codes of the protocol violations."""
    rng = random.Random(seed)
    entry = enter_and_consent(live, "fuzz", f"fuzz-{seed}-{secrets.token_hex(3)}")
    trial = entry["trials"][0]["trial_id"]
    url = trial_ws(live, trial, entry["token"])
    codes: Counter[str] = Counter()
    frames: list[dict[str, Any]] = []
    ws = await open_socket(url)
    reader = asyncio.create_task(_reader(ws, codes, frames))
    for _ in range(MESSAGES_PER_SOCKET):
        await ws.send(rng.choice(MAKERS)(rng))
        await asyncio.sleep(PACE_S)
    await asyncio.sleep(1.0)  # the last answers arrive
    await ws.close()
    await reader
    closes: list[int] = []
    for violation in (b"\xff\xfe{", b'{"type":"ping"}\xc3', b"x" * (WS_MAX_SIZE + 1)):
        ws = await open_socket(url)
        await recv_type(ws, "frame")
        await ws.send(violation, text=True)
        try:
            while True:
                await recv(ws)
        except ConnectionClosed:
            closes.append(ws.close_code or 0)
    # Afterwards the trial is still running and a valid pick is applied.
    ws = await open_socket(url)
    frame = await recv_type(ws, "frame")
    assert frame["status"] == "running"
    pick = frame["subtasks"][0]
    await ws.send(json.dumps({"type": "subtask", "name": pick}))
    tick = frame["tick"]
    while True:
        message = await recv(ws)
        assert message["type"] != "error", message
        if message["type"] == "frame" and message["human"]["subtask"] is not None:
            break
        assert message["type"] != "frame" or message["tick"] < tick + 10, "the valid pick was not applied"
    assert (await asyncio.to_thread(admin_trial, live, trial))["status"] == "running"
    await ws.close()
    assert frames and frames[-1]["tick"] > frames[0]["tick"]  # it ticked all along
    return codes, closes


def test_malformed_messages_never_break_a_live_trial(server: LiveServer) -> None:
    async def go() -> list[tuple[Counter[str], list[int]]]:
        return list(await asyncio.gather(*(_fuzz_socket(server, seed) for seed in range(SOCKETS))))

    results = asyncio.run(go())
    codes = sum((r[0] for r in results), Counter())
    assert set(codes) <= REFUSALS, codes
    assert sum(codes.values()) >= 0.97 * SOCKETS * MESSAGES_PER_SOCKET, codes  # each one got its answer
    assert codes["rate_limited"] < 0.05 * SOCKETS * MESSAGES_PER_SOCKET, codes  # they reached the parser
    assert {"malformed", "invalid_message", "unknown_type", "too_large"} <= set(codes)
    # Invalid UTF-8 closes that socket with 1007, a frame over the size limit with 1009.
    assert all(closes == [1007, 1007, 1009] for _, closes in results), results
    log = server.log_text()
    assert "Traceback" not in log and " ERROR " not in log, log[-5000:]
    assert log.count("invalid UTF-8 in a text frame") == 2 * SOCKETS
