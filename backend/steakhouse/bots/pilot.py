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
import dataclasses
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

from steakhouse.agents.humans import Population
from steakhouse.analysis import Analysis, AnalysisSpec, run
from steakhouse.analysis.report import Block, Heading, Paragraph, ReportFiles, write_report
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
def local_server(
    *, tick_hz: float | None = None, studies_dir: Path | None = None, simulated_seed: int | None = None
) -> Iterator[LocalServer]:
    """`steakhouse serve` in this process (a thread with its own event loop) on a temporary
    SQLite database, on a free loopback port; stopped and deleted on exit. `tick_hz` overrides
    every study's rate (None: each study's own). `simulated_seed`: the server runs on the
    simulated clock (server/game/sim_clock.py), its trial seeds drawn from this seed."""
    import uvicorn

    from steakhouse.server.game.sim_clock import SimulatedClock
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
        state = prepare(settings)
        if simulated_seed is not None:
            state = dataclasses.replace(state, sim_clock=SimulatedClock(simulated_seed))
        app = create_app(settings, state=state)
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


# A pilot's result is an estimate only if the planner nearly always answered in time and the
# team nearly always finished: otherwise it measures the machine (or the horizon), not the design.
MAX_MISS_RATE = 0.01
MIN_COMPLETION = 0.90


@dataclass(frozen=True)
class PilotQuality:
    """How far a pilot's numbers can be trusted, stated at the top of every report."""

    clock: str  # "simulated" (load-independent, sim_clock.py) or "wall"
    deadline_miss_rate: float | None  # share of measured ticks the planner missed
    completion_rate: float | None  # share of measured trials with every order delivered
    measured_trials: int

    @property
    def problems(self) -> list[str]:
        out = []
        if self.deadline_miss_rate is None or self.deadline_miss_rate > MAX_MISS_RATE:
            shown = "unknown" if self.deadline_miss_rate is None else f"{100 * self.deadline_miss_rate:.2f} %"
            out.append(f"planner deadline misses {shown} (more than {100 * MAX_MISS_RATE:.0f} %)")
        if self.completion_rate is None or self.completion_rate < MIN_COMPLETION:
            shown = "unknown" if self.completion_rate is None else f"{100 * self.completion_rate:.1f} %"
            out.append(f"trials completed {shown} (under {100 * MIN_COMPLETION:.0f} %)")
        return out

    @property
    def estimate(self) -> bool:
        return not self.problems

    def headline(self) -> str:
        miss = "unknown" if self.deadline_miss_rate is None else f"{100 * self.deadline_miss_rate:.2f} %"
        done = "unknown" if self.completion_rate is None else f"{100 * self.completion_rate:.1f} %"
        head = f"Deadline misses {miss} of measured ticks; trials completed {done} of {self.measured_trials}"
        head += f" ({self.clock} clock)."
        if self.estimate:
            return head + " The numbers below are an estimate under the model participants."
        return head + " NOT AN ESTIMATE: " + "; ".join(self.problems) + ". The numbers below describe this run only."

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "clock": self.clock,
            "deadline_miss_rate": self.deadline_miss_rate,
            "completion_rate": self.completion_rate,
            "measured_trials": self.measured_trials,
            "estimate": self.estimate,
            "problems": self.problems,
        }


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
    quality: PilotQuality
    human: dict[str, Any] = dataclasses.field(default_factory=dict)  # the model participants used

    @property
    def ok(self) -> int:
        return sum(r.ok for r in self.reports)

    @property
    def deadline_miss_rate(self) -> float | None:
        return self.quality.deadline_miss_rate

    def to_json_dict(self) -> dict[str, Any]:
        """`quality` first, then the `analyze --json` contract plus `n` and `seed` (docs/architecture.md)."""
        return {
            "quality": self.quality.to_json_dict(),
            "human": self.human,
            **self.analysis.to_json_dict(),
            "n": self.n,
            "seed": self.seed,
        }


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
    # In participant and trial order, whatever order the export has: sums then add up in the
    # same order on every run, to the last bit.
    order = pd.to_numeric(frame["position"], errors="coerce")
    frame = frame.assign(_order=order).sort_values([EXTERNAL_ID, "_order"], kind="stable").drop(columns="_order")
    notes = [f"Simulated pilot: model participants {prefix}-0 … (bots/mind.py), not people."]
    return frame, [*notes, *mask_unfinished(frame, list(dvs))]


def pilot_quality(frame: pd.DataFrame, clock: str) -> PilotQuality:
    """Deadline misses and completion over this pilot's measured trials (trials.csv rows)."""
    measured = frame[frame["practice"].str.lower() != "true"]
    ticks = pd.to_numeric(measured.get("timesteps"), errors="coerce").sum()
    misses = pd.to_numeric(measured.get("deadline_misses"), errors="coerce").sum()
    completed = measured.get("completed", pd.Series(dtype=str)).fillna("").str.lower() == "true"
    return PilotQuality(
        clock=clock,
        deadline_miss_rate=float(misses / ticks) if ticks else None,
        completion_rate=float(completed.mean()) if len(measured) else None,
        measured_trials=len(measured),
    )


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
    simulated_clock: bool = False,
    prefix: str | None = None,
    population: Population | None = None,
) -> PilotResult:
    """`simulated_clock`: the server runs on it (local_server(simulated_seed=...)): the
    participants acknowledge every frame and enter in order. `prefix` of the recruitment ids
    (default pilot-SEED-random, so pilots against one server do not meet)."""
    prefix = prefix or f"pilot-{seed}-{secrets.token_hex(3)}"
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
            simulated_clock=simulated_clock,
            population=population,
        )
    )
    download_exports(base_url, admin_token, study, out)
    frame, notes = pilot_frame(out / "trials.csv", prefix, dvs)
    quality = pilot_quality(frame, "simulated" if simulated_clock else "wall")
    human: dict[str, Any] = (
        {"human": "greedy", "noise_mean": noise, "kb_delay": kb_delay} if population is None else population.describe()
    )
    # Subjects by recruitment id (the pilot's own, pilot-SEED-i), not the server's random
    # participant ids: the same participants in the same order on every run.
    spec = AnalysisSpec(dvs=list(dvs), within=list(within), subject=EXTERNAL_ID, drop_incomplete=True)
    analysis = run(frame, spec)
    notes = [quality.headline(), *notes]
    results = {dv: r.model_copy(update={"notes": [*notes, *r.notes]}) for dv, r in analysis.results.items()}
    analysis = Analysis(spec=analysis.spec, results=results, cells=analysis.cells)
    title = f"simulated pilot of {study} (n = {n}, seed {seed})"
    files = write_report(analysis, out, title, preface=quality_blocks(quality, human))
    return PilotResult(study, n, seed, prefix, reports, analysis, out, files, quality, human)


def quality_blocks(quality: PilotQuality, human: dict[str, Any]) -> list[Block]:
    """The top of report.md: can these numbers be trusted, and who played."""
    who = ", ".join(f"{k} {v}" for k, v in human.items() if k != "population")
    traits = human.get("population") or {}
    if traits:
        who += " with " + ", ".join(f"{k} ~ N({v['mean']:g}, {v['sd']:g})" for k, v in traits.items())
    return [
        Heading(1, "Simulated pilot" + ("" if quality.estimate else ": not an estimate")),
        Paragraph(quality.headline()),
        Paragraph(f"Model participants: {who}."),
    ]
