"""The ready step (docs/websocket.md): a trial never started waits for the participant's
`ready` before its clock runs, or starts by itself after the study's `ready_timeout_s`; inputs
before it are refused; how long it waited and who started it go on the first stored row."""

from __future__ import annotations

import asyncio
import secrets
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.server.wsclient import (
    admin_trial,
    enter_and_consent,
    frame_at_least,
    open_socket,
    recv,
    recv_type,
    stored_events,
    trial_ws,
)
from tests.utils.server import LiveServer, live_server

STUDY = """
slug = "{slug}"
title = "ready step test"
horizon = 400
ready_timeout_s = {timeout}
consent = "Test consent."
instructions = "Test instructions."

[factors]
planner = ["greedy"]
layout = ["practice"]

[questionnaire]
preset = "none"

[completion]
code = "READY-OK"
"""


@pytest.fixture(scope="module")
def ready_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    root = tmp_path_factory.mktemp("ready")
    studies = root / "studies"
    studies.mkdir()
    (studies / "waits.toml").write_text(STUDY.format(slug="waits", timeout=600), encoding="utf-8")
    (studies / "quick.toml").write_text(STUDY.format(slug="quick", timeout=0.5), encoding="utf-8")
    (studies / "none.toml").write_text(STUDY.format(slug="none", timeout=0), encoding="utf-8")
    with live_server(f"sqlite:///{Path(root) / 'db.sqlite'}", studies_dir=studies, tick_hz=25.0) as server:
        yield server


def _first_row(server: LiveServer, trial: str) -> dict:
    rows = stored_events(server, trial)
    assert rows and rows[0]["tick"] == 0
    return rows[0]


def _wait_stored(server: LiveServer, trial: str) -> None:
    async def poll() -> None:
        for _ in range(200):
            if admin_trial(server, trial)["last_tick"]:
                return
            await asyncio.sleep(0.1)

    asyncio.run(poll())


def test_round_waits_for_ready_then_runs(ready_server: LiveServer) -> None:
    entry = enter_and_consent(ready_server, "waits", f"r-{secrets.token_hex(4)}")
    trial = entry["trials"][0]["trial_id"]

    async def go() -> tuple[dict, dict, dict]:
        ws = await open_socket(trial_ws(ready_server, trial, entry["token"]))
        ready = await recv(ws)  # before the first frame, so the client knows not to act
        first = await recv(ws)
        await ws.send('{"type":"subtask","name":"pickup_meat"}')
        refused = await recv_type(ws, "error")
        # Nothing ticks while the participant reads: no frame comes however long we wait.
        with pytest.raises(TimeoutError):
            await recv_type(ws, "frame", timeout=1.0)
        await ws.send('{"type":"ready"}')
        start = await recv_type(ws, "round_start")
        later = await frame_at_least(ws, 3)
        await ws.send('{"type":"ready"}')  # a second Start is harmless
        await frame_at_least(ws, later["tick"] + 2)
        await ws.close()
        return ready, first, {"refused": refused, "start": start, "later": later}

    ready, first, rest = asyncio.run(go())
    assert ready["type"] == "round_ready" and 0 < ready["timeout_s"] <= 600
    assert first["type"] == "frame" and first["tick"] == 0
    assert rest["refused"]["code"] == "not_started"
    assert rest["start"]["started_by"] == "participant"
    _wait_stored(ready_server, trial)
    row = _first_row(ready_server, trial)
    assert row["ready"]["started_by"] == "participant"
    assert row["ready"]["waited_s"] >= 1.0
    assert row["elapsed_s"] < row["ready"]["waited_s"]  # the clock started at Start, not on connect


def test_round_starts_by_itself_after_the_time_out(ready_server: LiveServer) -> None:
    entry = enter_and_consent(ready_server, "quick", f"r-{secrets.token_hex(4)}")
    trial = entry["trials"][0]["trial_id"]

    async def go() -> dict:
        ws = await open_socket(trial_ws(ready_server, trial, entry["token"]))
        assert (await recv(ws))["type"] == "round_ready"
        start = await recv_type(ws, "round_start", timeout=20.0)
        await frame_at_least(ws, 3)
        await ws.close()
        return start

    assert asyncio.run(go())["started_by"] == "timeout"
    _wait_stored(ready_server, trial)
    assert _first_row(ready_server, trial)["ready"]["started_by"] == "timeout"


def test_no_ready_step_when_the_study_has_none(ready_server: LiveServer) -> None:
    entry = enter_and_consent(ready_server, "none", f"r-{secrets.token_hex(4)}")
    trial = entry["trials"][0]["trial_id"]

    async def go() -> list[str]:
        ws = await open_socket(trial_ws(ready_server, trial, entry["token"]))
        kinds = [(await recv(ws))["type"]]
        kinds.append((await frame_at_least(ws, 3))["type"])
        await ws.close()
        return kinds

    assert asyncio.run(go()) == ["frame", "frame"]
