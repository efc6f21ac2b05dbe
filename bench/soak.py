"""Soak: model participants playing for minutes on one instance, then on three behind HAProxy.

    .venv/bin/python bench/soak.py [--participants 50] [--minutes 10] [--hz 5] [--planner greedy]
                                   [--setups 1 3] [--pg-url postgresql+psycopg://root@127.0.0.1:5432/test]

Each setup gets a fresh PostgreSQL database on the --pg-url server (created and dropped here)
and its own processes (`LocalCluster`: `steakhouse serve` instances, HAProxy for more than one).
`--participants` slots each run one bot participant after another (steakhouse.bots: entry,
consent, a one-trial island_1 study, completion) until `--minutes` have passed, so that many
play at once throughout. Reported per setup:
- errors: participants that did not reach their completion code, `error` messages the bots got,
  socket reconnects and retries;
- deadline misses and tick lateness p50/p99/max, over every stored tick (the server's own
  measure of how late each tick ran);
- memory per server process (RSS of each instance and its planner workers): after the first
  minute of play and at the end, and the growth between;
- events stored = ticks played: the stored event rows against the sum of every trial's last
  tick, and the trials whose stored ticks are not exactly 0..last-1.
The bots run in this process on the same machine. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import secrets
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import psycopg
import sqlalchemy as sa
from server import descendants  # bench/server.py (this script's folder is on sys.path)
from steakhouse.bots.participant import BotReport
from steakhouse.bots.swarm import run_bots
from steakhouse.cli.cluster import LocalCluster
from steakhouse.server.game.metrics import percentile

STUDY = """
slug = "soak"
title = "soak"
tick_hz = {hz}
consent = "Soak test."
instructions = "Soak test."

[factors]
planner = ["{planner}"]
layout = ["island_1"]

[questionnaire]
preset = "none"

[completion]
code = "SOAK-OK"
"""


@dataclass
class SetupResult:
    instances: int
    participants_run: int = 0
    participants_failed: int = 0
    error_messages: dict[str, int] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)  # the first few failed participants' errors
    reconnects: int = 0
    retries: int = 0
    trials: int = 0
    ticks_played: int = 0  # sum of every trial's last tick (the trials table)
    events_stored: int = 0
    trials_with_gaps: int = 0
    deadline_misses: int = 0
    lateness_p50_ms: float | None = None
    lateness_p99_ms: float | None = None
    lateness_max_ms: float | None = None
    rss_mb: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # pid: (1 min, end, growth)
    play_s: float = 0.0
    load_avg: float = 0.0


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def server_processes(cluster: LocalCluster) -> dict[str, int]:
    """name -> pid for every instance and its planner workers."""
    found = {}
    for name, node in cluster.instances.items():
        assert node.process is not None
        for i, pid in enumerate(descendants(node.process.pid)):
            found[name if i == 0 else f"{name}/worker{i}"] = pid
    return found


def fresh_database(pg_url: str) -> tuple[str, str]:
    name = f"steakhouse_soak_{secrets.token_hex(4)}"
    with psycopg.connect(pg_url.replace("+psycopg", ""), autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    return f"{pg_url.rsplit('/', 1)[0]}/{name}", name


def drop_database(pg_url: str, name: str) -> None:
    with psycopg.connect(pg_url.replace("+psycopg", ""), autocommit=True) as conn:
        conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


async def play(cluster: LocalCluster, args: argparse.Namespace, result: SetupResult) -> list[BotReport]:
    reports: list[BotReport] = []
    end = time.monotonic() + args.minutes * 60.0
    first_minute: dict[str, float] = {}

    async def slot(k: int) -> None:
        await asyncio.sleep(k * 0.1)
        run = 0
        while time.monotonic() < end:
            reports.extend(await run_bots(cluster.base_url, "soak", 1, seed=k * 10_000 + run, prefix=f"s{k}-{run}"))
            run += 1

    async def sample_memory() -> None:
        await asyncio.sleep(60.0 if args.minutes > 1.5 else args.minutes * 20.0)
        for name, pid in server_processes(cluster).items():
            first_minute[name] = rss_mb(pid) or 0.0

    sampler = asyncio.create_task(sample_memory())
    await asyncio.gather(*(slot(k) for k in range(args.participants)))
    await sampler
    for name, pid in server_processes(cluster).items():
        now = rss_mb(pid) or 0.0
        first = first_minute.get(name, now)
        result.rss_mb[name] = (round(first, 1), round(now, 1), round(now - first, 1))
    return reports


def measure(url: str, result: SetupResult) -> None:
    engine = sa.create_engine(url)
    try:
        with engine.connect() as conn:
            rows = conn.execute(
                sa.text(
                    "SELECT (payload->>'lateness_ms')::float AS late, (payload->>'deadline_miss')::boolean AS miss "
                    "FROM events"
                )
            ).all()
            lateness = [r.late for r in rows]
            result.events_stored = len(rows)
            result.deadline_misses = sum(1 for r in rows if r.miss)
            result.lateness_p50_ms = round(percentile(lateness, 50) or 0.0, 2)
            result.lateness_p99_ms = round(percentile(lateness, 99) or 0.0, 2)
            result.lateness_max_ms = round(max(lateness, default=0.0), 2)
            trials = conn.execute(
                sa.text(
                    "SELECT t.id, coalesce(t.last_tick, 0) AS last, count(e.id) AS n, "
                    "coalesce(min(e.tick), 0) AS lo, coalesce(max(e.tick), -1) AS hi "
                    "FROM trials t LEFT JOIN events e ON e.trial_id = t.id "
                    "WHERE t.status <> 'pending' GROUP BY t.id, t.last_tick"
                )
            ).all()
            result.trials = len(trials)
            result.ticks_played = sum(t.last for t in trials)
            result.trials_with_gaps = sum(1 for t in trials if not (t.n == t.last and t.lo == 0 and t.hi == t.last - 1))
    finally:
        engine.dispose()


def run_setup(instances: int, args: argparse.Namespace) -> SetupResult:
    result = SetupResult(instances=instances)
    workdir = Path(tempfile.mkdtemp(prefix="steakhouse-soak-"))
    (workdir / "studies").mkdir()
    (workdir / "studies" / "soak.toml").write_text(STUDY.format(hz=args.hz, planner=args.planner))
    url, name = fresh_database(args.pg_url)
    try:
        cluster = LocalCluster(
            url,
            instances=instances,
            workdir=workdir,
            proxy=instances > 1,
            serve_args=["--studies-dir", str(workdir / "studies"), "--log-level", "warning"],
        )
        with cluster:
            started = time.monotonic()
            reports = asyncio.run(play(cluster, args, result))
            result.play_s = round(time.monotonic() - started, 1)
            result.load_avg = round(os.getloadavg()[0], 2)
            time.sleep(1.5)  # the last flushes
        measure(url, result)
    finally:
        drop_database(args.pg_url, name)
    result.participants_run = len(reports)
    result.participants_failed = sum(1 for r in reports if not r.ok)
    for report in reports:
        if report.error:
            if len(result.failures) < 5:
                result.failures.append(report.error[:300])
            key = report.error.split(":", 1)[0]
            result.error_messages[f"failed: {key}"] = result.error_messages.get(f"failed: {key}", 0) + 1
        for trial in report.trials:
            result.reconnects += trial.reconnects
            result.retries += getattr(trial, "retries", 0)
            for code, count in trial.errors.items():
                result.error_messages[code] = result.error_messages.get(code, 0) + count
    return result


def show(r: SetupResult) -> None:
    growth = ", ".join(f"{k} {a}->{b} MB ({c:+})" for k, (a, b, c) in r.rss_mb.items())
    print(
        f"{r.instances} instance(s): {r.participants_run} participants ({r.participants_failed} failed), "
        f"errors {r.error_messages or 'none'}, reconnects {r.reconnects}, retries {r.retries}; "
        f"{r.trials} trials, events stored {r.events_stored} vs ticks played {r.ticks_played}, "
        f"trials with gaps {r.trials_with_gaps}; deadline misses {r.deadline_misses}; lateness p50 "
        f"{r.lateness_p50_ms} p99 {r.lateness_p99_ms} max {r.lateness_max_ms} ms; play {r.play_s}s, "
        f"load {r.load_avg}\n  memory: {growth}" + "".join(f"\n  failed: {f}" for f in r.failures),
        flush=True,
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--participants", type=int, default=50)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--hz", type=float, default=5.0)
    parser.add_argument("--planner", default="greedy")
    parser.add_argument("--setups", type=int, nargs="+", default=[1, 3], help="instance counts to run")
    parser.add_argument(
        "--pg-url", default=os.environ.get("STEAKHOUSE_TEST_PG_URL", "postgresql+psycopg://root@127.0.0.1:5432/test")
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = []
    for instances in args.setups:
        result = run_setup(instances, args)
        show(result)
        results.append(result)
    if args.json:
        print(json.dumps([asdict(r) for r in results], indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
