"""The websocket contract against a real server: bad input, token misuse, socket replacement,
disconnect/resume at the same tick, abandonment past the grace window, the admin live view."""

from __future__ import annotations

import asyncio
import json
import secrets
import subprocess
import sys
import time

from steakhouse.agents.context import kitchen
from steakhouse.domain.layout import resolve_layout
from steakhouse.sim.replay import replay

from tests.server.conftest import GRACE_S
from tests.server.masking import assert_blind, assert_masked
from tests.server.wsclient import (
    admin_trial,
    closed,
    enter_and_consent,
    frame_at_least,
    open_socket,
    recv,
    recv_type,
    stored_events,
    trial_ws,
)
from tests.utils.polling import wait_for
from tests.utils.server import LiveServer


def _pid() -> str:
    return f"ws-{secrets.token_hex(4)}"


def test_bad_messages_get_errors_and_change_nothing(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]
    bad = [
        ("{oops", "malformed"),
        ('["subtask"]', "malformed"),
        ('{"type":"dance"}', "unknown_type"),
        ('{"type":"subtask","name":"make_tea"}', "unknown_subtask"),
        ('{"type":"subtask","name":"deliver_dish"}', "subtask_unavailable"),
        ('{"type":"interrupt","action":"jump"}', "unknown_action"),
        ('{"type":"interrupt"}', "invalid_message"),
        (json.dumps({"type": "ping", "x": "y" * 10_000}), "too_large"),
    ]

    async def go() -> dict:
        ws = await open_socket(trial_ws(ws_server, trial, entry["token"]))
        first = await recv_type(ws, "frame")
        for raw, code in bad:
            await ws.send(raw)
            error = await recv_type(ws, "error")
            assert error["code"] == code, (raw, error)
            assert error["message"]
        await ws.send(b"\x00binary")
        assert (await recv_type(ws, "error"))["code"] == "malformed"
        await ws.send('{"type":"ping"}')
        later = await frame_at_least(ws, first["tick"] + 5)
        await ws.close()
        return later

    later = asyncio.run(go())
    # The idle human never moved and never got a subtask: none of it was applied.
    assert later["human"]["subtask"] is None
    rows = stored_events(ws_server, trial) if admin_trial(ws_server, trial)["last_tick"] else []
    assert all(not r["interrupt"] and r["subtask_picked"] is None and r["human_action"] == "stay" for r in rows)


def test_a_flood_is_rate_limited_and_the_trial_goes_on(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]

    async def go() -> None:
        ws = await open_socket(trial_ws(ws_server, trial, entry["token"]))
        first = await recv_type(ws, "frame")
        for _ in range(400):
            await ws.send('{"type":"ping"}')
        codes = []
        frame = first
        while frame["tick"] < first["tick"] + 10:
            message = await recv(ws)
            if message["type"] == "error":
                codes.append(message["code"])
            elif message["type"] == "frame":
                frame = message
        assert codes and set(codes) == {"rate_limited"}
        await ws.close()

    asyncio.run(go())


def test_tokens_that_do_not_own_the_trial_are_refused_before_any_frame(ws_server: LiveServer) -> None:
    owner = enter_and_consent(ws_server, "wstest", _pid())
    other = enter_and_consent(ws_server, "wstest", _pid())
    trial = owner["trials"][0]["trial_id"]

    async def refused(url: str) -> tuple[int | None, list[dict]]:
        ws = await open_socket(url)
        return await closed(ws)

    for url, code, close in [
        (trial_ws(ws_server, trial, other["token"]), "forbidden", 4403),
        (trial_ws(ws_server, trial, "not-a-token"), "forbidden", 4403),
        (trial_ws(ws_server, trial, None), "unauthorized", 4401),
        (trial_ws(ws_server, "t_doesnotexist", owner["token"]), "forbidden", 4403),
        # The owner, but not their current step (the practice comes first).
        (trial_ws(ws_server, owner["trials"][1]["trial_id"], owner["token"]), "not_current_trial", 4409),
    ]:
        close_code, seen = asyncio.run(refused(url))
        assert close_code == close, (url, close_code, seen)
        assert [m["type"] for m in seen] == ["error"] and seen[0]["code"] == code
    assert admin_trial(ws_server, trial)["status"] == "pending"


def test_a_second_socket_replaces_the_first(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]
    url = trial_ws(ws_server, trial, entry["token"])

    async def go() -> None:
        first = await open_socket(url)
        await recv_type(first, "frame")
        second = await open_socket(url)
        frame = await recv_type(second, "frame")
        code, seen = await closed(first)
        assert code == 4000 and first.close_reason
        assert any(m["type"] == "error" and m["code"] == "replaced" for m in seen)
        # The new socket drives the trial.
        await second.send(json.dumps({"type": "subtask", "name": "pickup_onion"}))
        later = await frame_at_least(second, frame["tick"] + 3)
        assert later["human"]["subtask"] == "pickup_onion" or later["human"]["holding"] == "onion"
        await second.close()

    asyncio.run(go())


def test_disconnect_pauses_and_reconnect_resumes_at_the_same_tick(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]
    url = trial_ws(ws_server, trial, entry["token"])

    async def play_until(tick: int) -> int:
        ws = await open_socket(url)
        frame = await recv_type(ws, "frame")
        await ws.send(json.dumps({"type": "subtask", "name": "pickup_meat"}))
        frame = await frame_at_least(ws, tick)
        await ws.close()
        return frame["tick"]

    seen = asyncio.run(play_until(10))
    paused = wait_for(lambda: admin_trial(ws_server, trial), lambda t: t["status"] == "paused")
    assert paused["last_tick"] >= seen
    time.sleep(1.0)  # the world does not advance without the participant: nothing to poll for
    assert admin_trial(ws_server, trial)["last_tick"] == paused["last_tick"]

    async def resume() -> dict:
        ws = await open_socket(url)
        frame = await recv_type(ws, "frame")
        await frame_at_least(ws, frame["tick"] + 3)
        await ws.close()
        return frame

    resumed = asyncio.run(resume())
    assert resumed["tick"] == paused["last_tick"]
    # The resumed ticks reach the store with the next flush.
    rows = wait_for(lambda: stored_events(ws_server, trial), lambda rs: len(rs) >= resumed["tick"] + 3)
    assert [r["tick"] for r in rows] == list(range(len(rows)))  # no tick lost or repeated
    pause = next(p for r in rows for p in r.get("pauses", []))
    assert pause["reason"] == "disconnect" and pause["tick"] == resumed["tick"] and pause["seconds"] >= 1.0
    detail = admin_trial(ws_server, trial)
    assert replay(kitchen(resolve_layout(detail["layout"])), detail["seed"], rows).ok


def test_past_the_grace_window_the_trial_is_abandoned_with_its_data(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]
    url = trial_ws(ws_server, trial, entry["token"])

    async def visit() -> None:
        ws = await open_socket(url)
        await frame_at_least(ws, 8)
        await ws.close()

    asyncio.run(visit())
    detail = wait_for(lambda: admin_trial(ws_server, trial), lambda t: t["status"] == "abandoned", timeout=GRACE_S + 20)
    rows = stored_events(ws_server, trial)
    assert len(rows) >= 8 and detail["metrics"]["timesteps"] == len(rows)
    # The disconnect that was never resumed is the trial's one pause, as long as the grace window.
    (pause,) = detail["metrics"]["pause_log"]
    assert pause["reason"] == "disconnect" and pause["seconds"] >= GRACE_S

    async def late() -> None:
        ws = await open_socket(url)
        end = await recv(ws)
        assert end["type"] == "trial_end" and end["status"] == "abandoned"
        assert_blind(json.dumps(end))
        await ws.send(json.dumps({"type": "subtask", "name": "pickup_meat"}))
        error = await recv_type(ws, "error")
        assert error["code"] == "trial_finished"
        await ws.close()

    asyncio.run(late())


def test_admin_live_view_gets_the_full_state_on_its_own_socket(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]
    admin_url = ws_server.ws_url(f"/ws/admin/trials/{trial}")

    async def go() -> None:
        code, seen = await closed(await open_socket(admin_url + "?token=wrong"))
        assert code == 4401 and seen[0]["code"] == "unauthorized"
        # A participant token is not an admin token.
        code, _ = await closed(await open_socket(admin_url + f"?token={entry['token']}"))
        assert code == 4401
        admin = await open_socket(admin_url + f"?token={ws_server.admin_token}")
        status = await recv(admin)
        assert status["type"] == "admin_status" and status["status"] == "pending"
        player = await open_socket(trial_ws(ws_server, trial, entry["token"]))
        frame = await recv_type(player, "frame")
        full = await recv_type(admin, "admin_frame")
        assert full["planner"] == "greedy" and full["robot"] is not None
        assert full["state"]["agents"][1]["pos"] == full["robot"]["pos"]
        assert "kb" in full and "kb_gap" in full and "fov" in full
        rate = full["instance_fallback_rate"]  # the whole server's recent share of fallback moves
        assert rate is None or 0.0 <= rate <= 1.0
        assert_masked(frame, 120.0)
        await admin.send('{"type":"subtask","name":"pickup_meat"}')
        assert (await recv_type(admin, "error"))["code"] == "read_only"
        await player.close()
        await admin.close()

    asyncio.run(go())


def test_the_time_limit_ends_a_trial_and_the_flow_moves_on(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wslimit", _pid())
    trial = entry["trials"][0]["trial_id"]

    async def go() -> dict:
        ws = await open_socket(trial_ws(ws_server, trial, entry["token"]))
        end = await recv_type(ws, "trial_end", timeout=30)
        await ws.close()
        return end

    end = asyncio.run(go())
    assert end["status"] == "done" and end["summary"]["reason"] == "time_limit"
    assert end["next"]["step"] == "complete"
    rows = stored_events(ws_server, trial)
    assert rows[-1]["end_reason"] == "time_limit" and rows[-1]["elapsed_s"] >= 1.5
    assert len(rows) < 100  # 1.5 s at 25 Hz, give or take: nowhere near the horizon


def test_the_bots_command_plays_participants_to_their_completion_codes(ws_server: LiveServer) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "bots",
            "--study",
            "wstest",
            "--n",
            "3",
            "--base",
            ws_server.base_url,
            "--json",
            "--prefix",
            _pid(),
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    reports = json.loads(result.stdout)
    assert len(reports) == 3 and all(r["ok"] and r["completion_code"] == "WSTEST-OK" for r in reports)
    for report in reports:
        assert [t["layout"] for t in report["trials"]] in (["practice", "island_1"], ["island_1", "practice"])
        assert all(t["frames"] > 0 and t["end"]["status"] == "done" for t in report["trials"])
        assert report["questionnaires"] == 2


def test_a_huge_message_closes_only_that_socket_and_the_trial_resumes(ws_server: LiveServer) -> None:
    entry = enter_and_consent(ws_server, "wstest", _pid())
    trial = entry["trials"][0]["trial_id"]
    url = trial_ws(ws_server, trial, entry["token"])

    async def go() -> None:
        ws = await open_socket(url)
        await recv_type(ws, "frame")
        await ws.send(json.dumps({"type": "ping", "pad": "x" * 200_000}))
        code, _ = await closed(ws)
        assert code == 1009  # message too big: refused before it was read
        again = await open_socket(url)
        frame = await recv_type(again, "frame")
        later = await frame_at_least(again, frame["tick"] + 2)
        assert later["status"] == "running"
        await again.close()

    asyncio.run(go())
