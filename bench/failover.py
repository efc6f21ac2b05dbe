"""How long a participant's game stays silent when the instance running it is killed (kill -9).

    python bench/failover.py [--instances 3] [--players 6] [--runs 3] [--tick-hz 10] [--json]

Starts a local cluster (`steakhouse cluster`'s: N instances and HAProxy on loopback, one fresh
PostgreSQL database next to --database-url's, dropped at the end), lets --players model
participants play a long trial through the proxy, then kills with SIGKILL the instance that runs
most of them. Each participant reconnects as the page does (deploy/haproxy.cfg routes it to
another instance; backoff 0.3 s doubling, jittered to 50-100 %, as frontend/js/net/socket.js).
For every trial of the killed instance it reports the silence (from the last frame before the
kill to the first frame after it, as the participant's socket received them) and the ticks
played again (the last ones the dead instance had not stored). The killed instance is restarted
between runs. Figures depend on the machine's load: it is printed beside them.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import signal
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import psycopg
import sqlalchemy as sa
from steakhouse.cli.cluster import LocalCluster
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed, InvalidStatus

STUDY = """
slug = "failover"
title = "failover bench"
horizon = 100000
disconnect_grace_s = 120
consent = "c"
instructions = "i"
[factors]
planner = ["greedy"]
layout = ["island_1"]
[questionnaire]
preset = "none"
[completion]
code = "FAILOVER-OK"
"""


STARTUP_TIMEOUT_S = 300.0


@dataclass
class Player:
    pid: str
    trial_id: str = ""
    frames: list[tuple[float, int]] = field(default_factory=list)  # (arrival, tick)
    stop: bool = False


async def _enter(base: str, pid: str) -> tuple[str, str]:
    async with httpx.AsyncClient(base_url=base, timeout=30.0) as http:
        entry = (
            await http.post("/api/studies/failover/participants", json={"external_ids": {"PROLIFIC_PID": pid}})
        ).json()
        auth = {"Authorization": f"Bearer {entry['token']}"}
        await http.post(f"/api/participants/{entry['participant_id']}/consent", headers=auth)
        return entry["trials"][0]["trial_id"], entry["token"]


async def _play(base: str, player: Player, seed: int) -> None:
    rng = random.Random(seed)
    player.trial_id, token = await _enter(base, player.pid)
    url = base.replace("http://", "ws://", 1) + f"/ws/trials/{player.trial_id}?token={token}"
    failures = 0
    while not player.stop:
        try:
            async with connect(url, open_timeout=10, max_size=2**22) as ws:
                async for raw in ws:
                    message = json.loads(raw)
                    if message.get("type") == "frame":
                        player.frames.append((time.monotonic(), int(message["tick"])))
                        failures = 0
                    if player.stop:
                        return
        except (ConnectionClosed, InvalidStatus, OSError, TimeoutError):
            pass
        failures += 1
        delay = min(5.0, 0.3 * 2 ** (failures - 1))
        await asyncio.sleep(delay * (0.5 + rng.random() / 2))


def _owners(url: str, trial_ids: list[str]) -> dict[str, str]:
    engine = sa.create_engine(url)
    try:
        with engine.connect() as conn:
            rows = conn.execute(
                sa.text("SELECT trial_id, owner FROM trial_leases WHERE trial_id IN :ids").bindparams(
                    sa.bindparam("ids", expanding=True)
                ),
                {"ids": trial_ids},
            )
            return {r.trial_id: r.owner for r in rows}
    finally:
        engine.dispose()


async def _until(check: Any, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return True
        await asyncio.sleep(0.05)
    return False


async def one_run(cluster: LocalCluster, run: int, players: int, warm_ticks: int) -> dict[str, Any]:
    team = [Player(pid=f"run{run}-p{i}") for i in range(players)]
    tasks = [asyncio.create_task(_play(cluster.base_url, p, seed=run * 1000 + i)) for i, p in enumerate(team)]
    try:
        if not await _until(lambda: all(len(p.frames) >= warm_ticks for p in team), 120):
            raise RuntimeError("the players did not start playing")
        owners = await asyncio.to_thread(_owners, cluster.database_url, [p.trial_id for p in team])
        victim = max(cluster.instances, key=lambda name: sum(1 for o in owners.values() if o == name))
        affected = [p for p in team if owners.get(p.trial_id) == victim]
        killed_at = time.monotonic()
        cluster.signal_instance(victim, signal.SIGKILL)
        after = {p.pid: len([f for f in p.frames if f[0] < killed_at]) for p in affected}
        recovered = await _until(lambda: all(len(p.frames) >= after[p.pid] + 10 for p in affected), 60)
    finally:
        for p in team:
            p.stop = True
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
    rows = []
    for p in affected:
        before = [f for f in p.frames if f[0] < killed_at]
        later = [f for f in p.frames if f[0] >= killed_at]
        if not before or not later:
            rows.append({"pid": p.pid, "silence_s": None, "replayed_ticks": None})
            continue
        rows.append(
            {
                "pid": p.pid,
                "silence_s": round(later[0][0] - before[-1][0], 3),
                "replayed_ticks": max(0, before[-1][1] - later[0][1] + 1),
            }
        )
    return {"victim": victim, "affected": len(affected), "recovered": recovered, "trials": rows}


def _fresh_database(base_url: str) -> tuple[str, str]:
    name = f"steakhouse_failover_{os.getpid()}"
    admin = base_url.replace("postgresql+psycopg://", "postgresql://", 1)
    with psycopg.connect(admin, autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        conn.execute(f'CREATE DATABASE "{name}"')
    return f"{base_url.rsplit('/', 1)[0]}/{name}", name


def _drop_database(base_url: str, name: str) -> None:
    admin = base_url.replace("postgresql+psycopg://", "postgresql://", 1)
    with psycopg.connect(admin, autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def measure(
    database_url: str, *, instances: int, players: int, runs: int, tick_hz: float, warm_ticks: int = 20
) -> dict[str, Any]:
    url, name = _fresh_database(database_url)
    workdir = Path(tempfile.mkdtemp(prefix="steakhouse-failover-"))
    studies = workdir / "studies"
    studies.mkdir()
    (studies / "failover.toml").write_text(STUDY, encoding="utf-8")
    args = ["--studies-dir", str(studies), "--tick-hz", str(tick_hz), "--log-level", "warning"]
    results = []
    cluster = LocalCluster(url, instances=instances, serve_args=args, workdir=workdir)
    try:
        for node in cluster.instances:  # one at a time: the first migrates; slow starts on a loaded machine
            cluster.start_instance(node, timeout=STARTUP_TIMEOUT_S)
        cluster.start_proxy()
        for run in range(runs):
            results.append(asyncio.run(one_run(cluster, run, players, warm_ticks)))
            cluster.start_instance(results[-1]["victim"], timeout=STARTUP_TIMEOUT_S)
    finally:
        cluster.stop()
        _drop_database(database_url, name)
    silences = [t["silence_s"] for r in results for t in r["trials"] if t["silence_s"] is not None]
    replayed = [t["replayed_ticks"] for r in results for t in r["trials"] if t["replayed_ticks"] is not None]
    return {
        "instances": instances,
        "players": players,
        "runs": runs,
        "tick_hz": tick_hz,
        "affected_trials": sum(r["affected"] for r in results),
        "recovered_all": all(r["recovered"] for r in results),
        "silence_s": {
            "p50": round(statistics.median(silences), 3) if silences else None,
            "max": max(silences) if silences else None,
            "all": sorted(silences),
        },
        "replayed_ticks_max": max(replayed) if replayed else None,
        "load_avg": [round(x, 2) for x in os.getloadavg()],
        "runs_detail": results,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--database-url",
        default=os.environ.get("STEAKHOUSE_TEST_PG_URL", "postgresql+psycopg://root@127.0.0.1:5432/test"),
        help="a PostgreSQL server (a fresh database is made next to this one)",
    )
    parser.add_argument("--instances", type=int, default=3)
    parser.add_argument("--players", type=int, default=6)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--tick-hz", type=float, default=10.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    out = measure(
        args.database_url, instances=args.instances, players=args.players, runs=args.runs, tick_hz=args.tick_hz
    )
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    setup = f"{out['instances']} instances behind HAProxy, {out['players']} players at {out['tick_hz']:g} Hz"
    print(f"{setup}, {out['runs']} kill -9 runs")
    print(f"trials on the killed instance: {out['affected_trials']} (all recovered: {out['recovered_all']})")
    s = out["silence_s"]
    print(f"silence after kill -9 (s): p50 {s['p50']}, max {s['max']}; each: {s['all']}")
    print(f"ticks played again (max): {out['replayed_ticks_max']}")
    print(f"load average after: {out['load_avg']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
