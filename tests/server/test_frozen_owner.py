"""A frozen instance after SIGCONT (issue 25, item 5): a trial that was not taken over goes on
without skipping a frame number (a late loop ticked twice back to back, 107 -> 109)."""

from __future__ import annotations

import asyncio
import json
import signal
import time
from pathlib import Path

import httpx
import pytest
from steakhouse.cli.cluster import LocalCluster
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed

from tests.server.cluster_player import enter, write_study
from tests.server.wsclient import recv
from tests.utils.db import fresh_postgres
from tests.utils.server import live_server

TICK_HZ = 20.0


@pytest.fixture(scope="module")
def studies(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("frozen-studies")
    write_study(directory, "long", 100_000, layout="island_1")
    return directory


def _args(studies: Path) -> list[str]:
    return ["--studies-dir", str(studies), "--tick-hz", str(TICK_HZ), "--log-level", "warning"]


async def _drain(ws: ClientConnection, quiet_s: float) -> list[dict]:
    """Every message until none came for `quiet_s` (or the socket closed)."""
    out = []
    try:
        while True:
            out.append(json.loads(await asyncio.wait_for(ws.recv(), quiet_s)))
    except (TimeoutError, ConnectionClosed):
        return out


def test_a_frozen_instance_not_taken_over_skips_no_frame_number(studies: Path, tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'db.sqlite'}"
    with live_server(url, studies_dir=studies, tick_hz=TICK_HZ) as server:

        async def go() -> list[int]:
            async with httpx.AsyncClient(base_url=server.base_url, timeout=30) as http:
                trial_id, token = await enter(http, "long", "frozen-alone")
            ws = await connect(server.ws_url(f"/ws/trials/{trial_id}?token={token}"), ping_interval=None)
            ticks: list[int] = []

            async def read_until(n: int) -> None:
                while len(ticks) < n:
                    message = await recv(ws, 30)
                    if message["type"] == "frame":
                        ticks.append(message["tick"])

            await read_until(10)
            # Shorter and longer than the point where the loop confirms its lease first.
            for freeze_s in (0.8, 2.0):
                server.process.send_signal(signal.SIGSTOP)
                time.sleep(freeze_s)
                server.process.send_signal(signal.SIGCONT)
                await read_until(len(ticks) + 10)
            await ws.close()
            return ticks

        ticks = asyncio.run(go())
    assert ticks == list(range(ticks[0], ticks[0] + len(ticks))), ticks


@pytest.mark.timeout(900)  # two instances start one after the other: minutes on a loaded machine
def test_a_fenced_instance_sends_no_stale_frame(pg_url: str, studies: Path, tmp_path: Path) -> None:
    with (
        fresh_postgres(pg_url) as url,
        LocalCluster(url, instances=2, serve_args=_args(studies), workdir=tmp_path, proxy=False) as cluster,
    ):
        first, second = cluster.instances["node1"], cluster.instances["node2"]

        async def go() -> tuple[list[dict], int | None]:
            async with httpx.AsyncClient(base_url=first.url, timeout=30) as http:
                trial_id, token = await enter(http, "long", "frozen-taken")
            path = f"/ws/trials/{trial_id}?token={token}"
            old = await connect(first.url.replace("http", "ws") + path, ping_interval=None)
            while (await recv(old, 20)).get("tick", 0) < 20:
                pass
            cluster.signal_instance("node1", signal.SIGSTOP)
            await _drain(old, 0.5)  # what node1 sent before it froze
            # node2 takes the trial once node1's lease has run out.
            while True:
                new = await connect(second.url.replace("http", "ws") + path, ping_interval=None)
                first_message = await recv(new, 60)
                if first_message["type"] == "frame":
                    break
                await _drain(new, 5)
                await asyncio.sleep(0.3)
            while (await recv(new, 60)).get("tick", 0) < first_message["tick"] + 10:
                pass
            cluster.signal_instance("node1", signal.SIGCONT)  # it wakes up believing it owns the trial
            after = await _drain(old, 10)
            await new.close()
            return after, old.close_code

        after, close_code = asyncio.run(go())
    assert [m for m in after if m.get("type") == "frame"] == [], after
    assert [m.get("code") for m in after] == ["owned_elsewhere"], after
    assert close_code == 4503
