"""A simulated pilot study: N model participants through a real server, the export, the ANOVA.

    with local_server(tick_hz=10) as server:        # a fresh server on a temporary SQLite file
        result = run_pilot(server.base_url, server.admin_token, "paper_2x2", n=27, seed=0, out=dir)

Everything goes through the public protocol: the participants use the participant API and
websocket (bots/participant.py), the export is downloaded from the admin API (so `--base` works
against any running server), and the analysis is the dashboard's: the study's dependent
variables by planner × layout, rows of this pilot's participants only (their recruitment ids
carry the pilot's prefix), trials not done as missing cells, participants missing a cell
dropped and listed.
"""

from __future__ import annotations

import asyncio
import contextlib
import secrets
import socket
import tempfile
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pandas as pd

from steakhouse.analysis import Analysis, AnalysisSpec, run
from steakhouse.analysis.report import ReportFiles, write_report
from steakhouse.bots.participant import BotReport
from steakhouse.bots.swarm import run_bots
from steakhouse.server.services.analysis import mask_unfinished

EXPORTS = ("trials.csv", "events.csv", "questionnaires.csv", "participants.csv")
EXTERNAL_ID = "ext_PROLIFIC_PID"


class PilotError(RuntimeError):
    pass


@dataclass(frozen=True)
class LocalServer:
    base_url: str
    admin_token: str
    data_dir: Path


@contextlib.contextmanager
def local_server(*, tick_hz: float, studies_dir: Path | None = None) -> Iterator[LocalServer]:
    """`steakhouse serve` in this process (a thread with its own event loop) on a temporary
    SQLite database, on a free loopback port; stopped and deleted on exit."""
    import uvicorn

    from steakhouse.server.main import create_app
    from steakhouse.server.settings import Settings
    from steakhouse.server.state import prepare

    with tempfile.TemporaryDirectory(prefix="steakhouse-pilot-") as tmp:
        token = secrets.token_urlsafe(24)
        # Its only clients are the pilot's own bots, all from 127.0.0.1: no entry rate limit.
        options: dict[str, Any] = {
            "data_dir": Path(tmp),
            "tick_hz": tick_hz,
            "admin_token": token,
            "entry_rate_per_s": 0,
        }
        if studies_dir is not None:
            options["studies_dir"] = studies_dir
        settings = Settings(**options)
        app = create_app(settings, state=prepare(settings))
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
        config = uvicorn.Config(app, log_level="warning", log_config=None, ws_max_size=64 * 1024)
        server = uvicorn.Server(config)
        thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, name="pilot-server", daemon=True)
        thread.start()
        try:
            _wait_healthy(f"http://127.0.0.1:{port}", thread)
            yield LocalServer(f"http://127.0.0.1:{port}", token, Path(tmp))
        finally:
            server.should_exit = True
            thread.join(timeout=30)
            sock.close()


def _wait_healthy(base: str, thread: threading.Thread, timeout: float = 60.0) -> None:
    with httpx.Client(base_url=base, timeout=2.0) as http:
        for _ in range(int(timeout / 0.1)):
            if not thread.is_alive():
                raise PilotError("the in-process server stopped during startup")
            with contextlib.suppress(httpx.HTTPError):
                if http.get("/healthz").status_code == 200:
                    return
            threading.Event().wait(0.1)
    raise PilotError(f"the in-process server did not answer /healthz within {timeout:.0f} s")


@dataclass(frozen=True)
class PilotResult:
    study: str
    n: int
    seed: int
    prefix: str
    reports: list[BotReport]
    analysis: Analysis
    out: Path
    files: ReportFiles
    deadline_miss_rate: float | None  # share of the pilot's measured ticks the planner missed

    @property
    def ok(self) -> int:
        return sum(r.ok for r in self.reports)

    def to_json_dict(self) -> dict[str, Any]:
        """The `analyze --json` contract plus `n` and `seed` (docs/architecture.md)."""
        return {**self.analysis.to_json_dict(), "n": self.n, "seed": self.seed}


def download_exports(base_url: str, admin_token: str, study: str, out: Path) -> None:
    """The study's CSV files and codebook from the admin API, into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    headers = {"Authorization": f"Bearer {admin_token}"}
    with httpx.Client(base_url=base_url, timeout=300.0, headers=headers) as http:
        for name in (*EXPORTS, "codebook.md"):
            with http.stream("GET", f"/api/admin/studies/{study}/export/{name}") as response:
                if response.status_code != 200:
                    response.read()
                    raise PilotError(f"export {name}: {response.status_code} {response.text[:300]}")
                with (out / name).open("wb") as fh:
                    for chunk in response.iter_bytes():
                        fh.write(chunk)


def pilot_frame(trials_csv: Path, prefix: str, dvs: tuple[str, ...]) -> tuple[pd.DataFrame, list[str]]:
    """This pilot's rows of trials.csv; trials not done become missing cells (said in a note)."""
    frame = pd.read_csv(trials_csv, dtype=str, encoding="utf-8-sig")
    if EXTERNAL_ID not in frame.columns:
        raise PilotError(f"{trials_csv} has no {EXTERNAL_ID} column: no pilot participant reached the study")
    frame = frame[frame[EXTERNAL_ID].fillna("").str.startswith(f"{prefix}-")].copy()
    if frame.empty:
        raise PilotError(f"no trials of this pilot ({prefix}-*) in {trials_csv}")
    notes = [f"Simulated pilot: model participants {prefix}-0 … (bots/mind.py), not people."]
    return frame, [*notes, *mask_unfinished(frame, list(dvs))]


def _miss_rate(frame: pd.DataFrame) -> float | None:
    measured = frame[frame["practice"].str.lower() != "true"]
    ticks = pd.to_numeric(measured.get("timesteps"), errors="coerce").sum()
    misses = pd.to_numeric(measured.get("deadline_misses"), errors="coerce").sum()
    return float(misses / ticks) if ticks else None


def run_pilot(
    base_url: str,
    admin_token: str,
    study: str,
    *,
    n: int,
    seed: int,
    out: Path,
    dvs: tuple[str, ...],
    within: tuple[str, ...] = ("planner", "layout"),
    noise: float = 0.1,
    kb_delay: int = 3,
    concurrency: int | None = None,
    on_done: Callable[[BotReport], None] | None = None,
) -> PilotResult:
    prefix = f"pilot-{seed}-{secrets.token_hex(3)}"
    reports = asyncio.run(
        run_bots(
            base_url,
            study,
            n,
            seed=seed,
            noise=noise,
            kb_delay=kb_delay,
            prefix=prefix,
            concurrency=concurrency,
            on_done=on_done,
        )
    )
    download_exports(base_url, admin_token, study, out)
    frame, notes = pilot_frame(out / "trials.csv", prefix, dvs)
    spec = AnalysisSpec(dvs=list(dvs), within=list(within), drop_incomplete=True)
    analysis = run(frame, spec)
    results = {dv: r.model_copy(update={"notes": [*notes, *r.notes]}) for dv, r in analysis.results.items()}
    analysis = Analysis(spec=analysis.spec, results=results, cells=analysis.cells)
    files = write_report(analysis, out, f"simulated pilot of {study} (n = {n}, seed {seed})")
    return PilotResult(study, n, seed, prefix, reports, analysis, out, files, _miss_rate(frame))
