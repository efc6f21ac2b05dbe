"""kill -9 of the server mid-trial, then a restart on the same database: what was kept, and the
trial resumes from its last stored tick and re-simulates bit for bit across the crash."""

from __future__ import annotations

import asyncio
import json
import secrets
from pathlib import Path

from steakhouse.agents.context import kitchen
from steakhouse.bots.mind import ModelMind
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.sim.replay import replay

from tests.server.conftest import TICK_HZ
from tests.server.masking import assert_masked
from tests.server.wsclient import admin_trial, enter_and_consent, open_socket, recv, stored_events, trial_ws
from tests.utils.server import live_server


async def _play(url: str, policy: ModelMind, *, until_tick: int | None = None) -> tuple[int, dict | None]:
    """Play with the model participant; stop at `until_tick` (socket left open) or at trial_end."""
    ws = await open_socket(url)
    last = -1
    while True:
        message = await recv(ws, 20.0)
        if message["type"] == "trial_end":
            await ws.close()
            return last, message
        if message["type"] != "frame":
            continue
        assert_masked(message, 120.0)
        last = message["tick"]
        if until_tick is not None and last >= until_tick:
            return last, None  # the socket stays open: the kill cuts it
        choice = policy.on_frame(message)
        if choice is not None and message["status"] == "running":
            await ws.send(json.dumps(choice.message()))


def test_kill_9_mid_trial_then_restart_resumes_from_the_stored_state(fresh_db_url: str, wstest_dir: Path) -> None:
    token = secrets.token_urlsafe(16)
    # One instance name for both lives: the restarted one knows the dead one's leases are its own.
    same = ("--instance-id", "crash-test")
    with live_server(
        fresh_db_url, studies_dir=wstest_dir, tick_hz=TICK_HZ, admin_token=token, extra_args=same
    ) as first:
        entry = enter_and_consent(first, "wstest", f"crash-{secrets.token_hex(4)}")
        trial = entry["trials"][0]["trial_id"]
        policy = ModelMind(kitchen(resolve_layout(entry["trials"][0]["layout"])), make_rng(3, "participant"), noise=0.2)
        seen, _ = asyncio.run(_play(trial_ws(first, trial, entry["token"]), policy, until_tick=50))
        first.process.kill()  # SIGKILL: no shutdown hook runs
        first.process.wait(timeout=10)

    with live_server(
        fresh_db_url, studies_dir=wstest_dir, tick_hz=TICK_HZ, admin_token=token, extra_args=same
    ) as second:
        kept = admin_trial(second, trial)
        rows = stored_events(second, trial)
        # Recovered as paused; at most about a second of ticks lost; the kept rows are whole.
        assert kept["status"] == "paused"
        assert seen - TICK_HZ * 1.0 <= kept["last_tick"] <= seen + 1
        assert [r["tick"] for r in rows] == list(range(kept["last_tick"]))
        layout = resolve_layout(kept["layout"])
        assert replay(kitchen(layout), kept["seed"], rows).ok

        async def resume() -> tuple[int, dict | None, int]:
            ws = await open_socket(trial_ws(second, trial, entry["token"]))
            first_frame = await recv(ws)
            assert first_frame["type"] == "frame", first_frame
            await ws.close()
            last, end = await _play(trial_ws(second, trial, entry["token"]), policy)
            return first_frame["tick"], end, last

        resumed_at, end, last = asyncio.run(resume())
        assert resumed_at == kept["last_tick"]
        assert end is not None and end["status"] == "done"
        done = admin_trial(second, trial)
        all_rows = stored_events(second, trial)
        assert done["status"] == "done" and done["metrics"]["timesteps"] == len(all_rows) == last
        assert [r["tick"] for r in all_rows] == list(range(len(all_rows)))
        # Everything before the crash is unchanged, and the whole trial re-simulates.
        assert all_rows[: len(rows)] == rows
        assert replay(kitchen(layout), kept["seed"], all_rows).ok
        reasons = [p["reason"] for r in all_rows for p in r.get("pauses", [])]
        assert "server_restart" in reasons
        assert done["metrics"]["memory_restored"] is True
