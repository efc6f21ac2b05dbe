"""N concurrent bot trials against one real server at 5 Hz: tick lateness, deadline misses, CPU.

    .venv/bin/python bench/server.py [--n 1 10 25 50] [--hz 5] [--ticks 100] [--planner greedy]
                                     [--param key=value ...] [--database-url URL] [--repeat R]
                                     [--no-search] [--json]

For each N a fresh `steakhouse serve` (subprocess, fresh SQLite file unless --database-url) runs a
one-trial study (`--planner` on island_1, horizon `--ticks`); N scripted participants enter, then
all open their trial sockets at once and play to the end over the real protocol. Reported:
- lateness p50/p99/max (ms) over every tick of every trial, as the server measured and stored it
  (how late each tick ran against its schedule);
- deadline misses: robot decisions not answered by the tick they were for (fallback moves);
- CPU per trial: CPU time of the server and its planner workers during the play phase, divided
  by N and by the play time, as a percentage of one core; and CPU ms per tick.
After the list, unless --no-search, N doubles from the last passing N, then bisects, to find the
largest N whose p99 lateness stays under 20 ms (with --repeat R, each N is run R times and the
run with the median p99 counts). The bots run in this process on the same machine, so they take
CPU from the server; their own CPU and the machine's load average are reported. Nothing is
asserted.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import resource
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import httpx
from steakhouse.bots.participant import ModelParticipant, TrialReport
from steakhouse.server.game.metrics import percentile
from steakhouse.sim.cells import as_bool

REPO = Path(__file__).resolve().parents[1]
LATENESS_TARGET_MS = 20.0
CLK_TCK = os.sysconf("SC_CLK_TCK")


@dataclass
class Result:
    n: int
    completed_trials: int
    ticks: int
    lateness_p50_ms: float | None
    lateness_p99_ms: float | None
    lateness_max_ms: float | None
    deadline_misses: int
    planner_ms_p50: float | None
    planner_ms_p95: float | None
    compute_ms_p50: float | None  # inside the worker; planner_ms minus this is the wait for a worker
    compute_ms_p95: float | None
    cpu_per_trial_pct: float
    cpu_ms_per_tick: float
    server_cpu_ms_per_tick: float  # the server process alone (tick loop, frames, sockets, database)
    play_s: float
    bots_cpu_s: float
    load_avg: float  # the machine's 1-minute load average after the play phase (others' work too)

    @property
    def ok(self) -> bool:
        return self.lateness_p99_ms is not None and self.lateness_p99_ms < LATENESS_TARGET_MS


def study_toml(planner: str, params: dict[str, Any], hz: float, ticks: int) -> str:
    lines = [
        'slug = "bench"',
        'title = "server benchmark"',
        f"tick_hz = {hz}",
        f"horizon = {ticks}",
        "disconnect_grace_s = 30",
        'consent = "bench"',
        'instructions = "bench"',
        "[factors]",
        f'planner = ["{planner}"]',
        'layout = ["island_1"]',
        "[questionnaire]",
        'preset = "none"',
        "[completion]",
        'code = "BENCH-OK"',
    ]
    if params:
        lines.append(f"[planners.{planner}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in params.items()]
    return "\n".join(lines) + "\n"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def descendants(pid: int) -> list[int]:
    """pid and every process below it (the planner workers), from /proc."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(children.get(p, []))
    return out


def cpu_seconds(pids: list[int]) -> float:
    total = 0
    for p in pids:
        try:
            fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])  # utime + stime
    return total / CLK_TCK


class Server:
    def __init__(self, studies: Path, database_url: str | None, hz: float) -> None:
        self.workdir = Path(tempfile.mkdtemp(prefix="steakhouse-bench-"))
        self.admin = secrets.token_urlsafe(16)
        url = database_url or f"sqlite:///{self.workdir / 'bench.db'}"
        self.base = f"http://127.0.0.1:{free_port()}"
        # Warning level: an access-log line per request would cost the server CPU under test.
        args = [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "serve",
            "--port",
            self.base.rsplit(":", 1)[1],
            "--database-url",
            url,
            "--data-dir",
            str(self.workdir),
            "--studies-dir",
            str(studies),
            "--tick-hz",
            str(hz),
            "--log-level",
            "warning",
        ]
        env = {**os.environ, "STEAKHOUSE_ADMIN_TOKEN": self.admin, "PYTHONUNBUFFERED": "1"}
        self.log = self.workdir / "server.log"
        with self.log.open("wb") as log:
            self.proc = subprocess.Popen(args, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            self._wait()
        except BaseException:
            self.stop()  # never leave a server behind
            raise

    def _wait(self) -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError("server exited:\n" + self.log.read_text())
            try:
                if httpx.get(self.base + "/healthz", timeout=2).status_code == 200:
                    return
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        raise TimeoutError("server did not start:\n" + self.log.read_text())

    def stop(self) -> None:
        if self.proc.poll() is not None:
            return
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()


async def enrol(base: str, i: int, sem: asyncio.Semaphore) -> ModelParticipant:
    async with sem, httpx.AsyncClient(base_url=base, timeout=60) as http:
        bot = ModelParticipant(base, "bench", f"bench-{i}", seed=i)
        r = await http.post("/api/studies/bench/participants", json={"external_ids": {"PROLIFIC_PID": bot.name}})
        r.raise_for_status()
        entry = r.json()
        bot.token = entry["token"]
        headers = {"Authorization": f"Bearer {bot.token}"}
        (await http.post(f"/api/participants/{entry['participant_id']}/consent", headers=headers)).raise_for_status()
        bot.trial = entry["trials"][0]  # type: ignore[attr-defined]
        return bot


async def play_all(bots: list[ModelParticipant]) -> list[TrialReport]:
    reports = [
        TrialReport(trial_id=b.trial["trial_id"], practice=False, layout="island_1")  # type: ignore[attr-defined]
        for b in bots
    ]
    # A bot that fails (refused, lost its socket) is counted as a trial not done, not a crash.
    await asyncio.gather(*(b.play(r) for b, r in zip(bots, reports, strict=True)), return_exceptions=True)
    return reports


def events(base: str, admin: str, trial_id: str) -> list[dict[str, Any]]:
    r = httpx.get(
        f"{base}/api/admin/trials/{trial_id}/events",
        params={"limit": 10_000},
        headers={"Authorization": f"Bearer {admin}"},
        timeout=60,
    )
    r.raise_for_status()
    return [e["payload"] for e in r.json()["events"]]


def run_one(n: int, studies: Path, args: argparse.Namespace) -> Result:
    server = Server(studies, args.database_url, args.hz)
    try:

        async def main() -> tuple[list[TrialReport], float, float, float]:
            sem = asyncio.Semaphore(16)
            bots = await asyncio.gather(*(enrol(server.base, i, sem) for i in range(n)))
            pids = descendants(server.proc.pid)
            cpu0, own0, t0 = cpu_seconds(pids), cpu_seconds([server.proc.pid]), time.monotonic()
            reports = await play_all(list(bots))
            cpu = cpu_seconds(descendants(server.proc.pid)) - cpu0
            return reports, cpu, cpu_seconds([server.proc.pid]) - own0, time.monotonic() - t0

        self_cpu0 = resource.getrusage(resource.RUSAGE_SELF)
        reports, cpu, own_cpu, play_s = asyncio.run(main())
        self_cpu1 = resource.getrusage(resource.RUSAGE_SELF)
        load = os.getloadavg()[0]
        time.sleep(1.0)  # the final flushes
        lateness: list[float] = []
        planner: list[float] = []
        compute: list[float] = []
        misses = ticks = 0
        for report in reports:
            for row in events(server.base, server.admin, report.trial_id):
                ticks += 1
                lateness.append(float(row["lateness_ms"]))
                if as_bool(row["deadline_miss"]):
                    misses += 1
                elif row.get("planner_ms") is not None:
                    planner.append(float(row["planner_ms"]))
                    if row.get("planner_compute_ms") is not None:
                        compute.append(float(row["planner_compute_ms"]))
    finally:
        server.stop()

    def r(v: float | None) -> float | None:
        return None if v is None else round(v, 2)

    return Result(
        n=n,
        completed_trials=sum(1 for rep in reports if rep.end and rep.end.get("status") == "done"),
        ticks=ticks,
        lateness_p50_ms=r(percentile(lateness, 50)),
        lateness_p99_ms=r(percentile(lateness, 99)),
        lateness_max_ms=r(max(lateness) if lateness else None),
        deadline_misses=misses,
        planner_ms_p50=r(percentile(planner, 50)),
        planner_ms_p95=r(percentile(planner, 95)),
        compute_ms_p50=r(percentile(compute, 50)),
        compute_ms_p95=r(percentile(compute, 95)),
        cpu_per_trial_pct=round(100.0 * cpu / n / play_s, 2),
        cpu_ms_per_tick=round(1000.0 * cpu / max(1, ticks), 3),
        server_cpu_ms_per_tick=round(1000.0 * own_cpu / max(1, ticks), 3),
        play_s=round(play_s, 1),
        bots_cpu_s=round((self_cpu1.ru_utime + self_cpu1.ru_stime) - (self_cpu0.ru_utime + self_cpu0.ru_stime), 1),
        load_avg=round(load, 2),
    )


def show(res: Result) -> None:
    print(
        f"N={res.n:4d}  lateness p50 {res.lateness_p50_ms} ms  p99 {res.lateness_p99_ms} ms"
        f"  max {res.lateness_max_ms} ms"
        f"  misses {res.deadline_misses}/{res.ticks}  planner p50/p95 {res.planner_ms_p50}/{res.planner_ms_p95} ms"
        f" (compute {res.compute_ms_p50}/{res.compute_ms_p95})"
        f"  CPU/trial {res.cpu_per_trial_pct}% of a core ({res.cpu_ms_per_tick} ms/tick,"
        f" server process {res.server_cpu_ms_per_tick})"
        f"  trials done {res.completed_trials}/{res.n}  play {res.play_s}s  bots CPU {res.bots_cpu_s}s"
        f"  load {res.load_avg}",
        flush=True,
    )


def parse_params(items: list[str]) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for item in items:
        key, _, value = item.partition("=")
        try:
            params[key] = json.loads(value)
        except json.JSONDecodeError:
            params[key] = value
    return params


def _interrupt(*_: object) -> None:
    raise KeyboardInterrupt


def main() -> int:
    # SIGTERM (e.g. `timeout`) unwinds like Ctrl-C, so the `finally` stops the server under test.
    signal.signal(signal.SIGTERM, _interrupt)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, nargs="+", default=[1, 10, 25, 50])
    parser.add_argument("--hz", type=float, default=5.0)
    parser.add_argument("--ticks", type=int, default=100, help="trial length (horizon)")
    parser.add_argument("--planner", default="greedy")
    parser.add_argument("--param", action="append", default=[], help="planner parameter key=value")
    parser.add_argument("--database-url", default=None)
    parser.add_argument("--no-search", action="store_true", help="skip the search for the largest N")
    parser.add_argument("--max-n", type=int, default=800, help="stop the search here")
    parser.add_argument("--repeat", type=int, default=1, help="runs per N; the median p99 run counts")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    studies = Path(tempfile.mkdtemp(prefix="steakhouse-bench-studies-"))
    (studies / "bench.toml").write_text(study_toml(args.planner, parse_params(args.param), args.hz, args.ticks))
    print(f"planner {args.planner}, {args.hz} Hz, {args.ticks} ticks per trial, {os.cpu_count()} CPUs", flush=True)
    results: dict[int, Result] = {}

    def measure(n: int) -> Result:
        """`--repeat` runs at N; the one with the median p99 lateness stands for N (the machine
        is shared, so single runs scatter)."""
        runs = []
        for _ in range(args.repeat):
            runs.append(run_one(n, studies, args))
            show(runs[-1])
        runs.sort(key=lambda r: float("inf") if r.lateness_p99_ms is None else r.lateness_p99_ms)
        return runs[len(runs) // 2]

    for n in args.n:
        results[n] = measure(n)
    if not args.no_search:
        passing = [n for n, res in results.items() if res.ok]
        failing = [n for n, res in results.items() if not res.ok]
        lo = max(passing, default=0)
        hi = min((n for n in failing if n > lo), default=None)
        while hi is None and lo and lo * 2 <= args.max_n:
            n = lo * 2
            results[n] = measure(n)
            lo, hi = (n, None) if results[n].ok else (lo, n)
        while hi is not None and hi - lo > max(2, lo // 10):
            n = (lo + hi) // 2
            results[n] = measure(n)
            lo, hi = (n, hi) if results[n].ok else (lo, n)
        print(
            f"largest N with p99 lateness < {LATENESS_TARGET_MS:.0f} ms: {lo or 'none'}"
            + ("" if hi is not None else f" (search stopped at --max-n {args.max_n})"),
            flush=True,
        )
    if args.repeat > 1:
        print("median runs:")
        for n in sorted(results):
            show(results[n])
    if args.json:
        print(json.dumps([{**asdict(r), "ok": r.ok} for r in results.values()], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
