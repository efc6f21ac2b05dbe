"""Simulated pilots started from the dashboard: `steakhouse pilot` in a child process.

A pilot never touches the study's real data: the child runs its own in-process server on a
temporary SQLite database (bots/pilot.py) and writes the export and report into a folder of its
own under the data dir. It runs as a separate process so its model participants and engine do
not share this server's event loop or GIL with the live trials. One pilot at a time per server:
a pilot is CPU-heavy and a second one would only slow both (and the live trials).
"""

from __future__ import annotations

import asyncio
import base64
import concurrent.futures
import contextlib
import json
import re
import secrets
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from steakhouse.server.settings import Settings

MAX_N = 200
# tqdm's progress line on the child's stderr: "pilot paper_2x2:  40%|…| 4/10 [...]".
_PROGRESS = re.compile(r"(\d+)/(\d+) \[")


class PilotBusy(RuntimeError):
    pass


@dataclass
class Pilot:
    pilot_id: str
    study: str
    n: int
    seed: int
    out: Path
    human: str = "greedy"  # the participants' simulated human (bots/frame_human.py)
    population: tuple[str, ...] = ()  # its traits, TRAIT=MEAN:SD
    status: str = "running"  # running | done | failed
    done: int = 0
    error: str | None = None
    result: dict[str, Any] | None = None  # the pilot's `--json` (analyze JSON + n + seed)
    process: asyncio.subprocess.Process | None = field(default=None, repr=False)

    def public(self) -> dict[str, Any]:
        results = None
        if self.result is not None:
            results = {k: v for k, v in self.result.items() if k not in ("n", "seed", "quality", "human")}
        return {
            "pilot_id": self.pilot_id,
            "study": self.study,
            "n": self.n,
            "seed": self.seed,
            "status": self.status,
            "participants_done": self.done,
            "error": self.error,
            # Deadline misses, completion, and whether the result may be called an estimate
            # (bots/pilot.py PilotQuality); which model participants played.
            "quality": None if self.result is None else self.result.get("quality"),
            "human": self.result.get("human") if self.result else {"human": self.human, "population": self.population},
            "results": results,
        }

    def report_html(self) -> str:
        """The pilot's report.html with its plots inlined (self-contained, like the study's)."""
        page = (self.out / "report.html").read_text(encoding="utf-8")
        for png in self.out.glob("*.png"):
            data = base64.b64encode(png.read_bytes()).decode()
            page = page.replace(f'src="{png.name}"', f'src="data:image/png;base64,{data}"')
        return page


class PilotRunner:
    """Made in the app's lifespan (on its event loop); `start` may be called from any thread
    (FastAPI runs plain `def` routes in a worker thread)."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        self.pilots: dict[str, Pilot] = {}
        self._loop = asyncio.get_running_loop()
        self._runs: set[concurrent.futures.Future[None]] = set()
        self._lock = threading.Lock()  # two requests at once must not both start a pilot

    def running(self) -> Pilot | None:
        return next((p for p in self.pilots.values() if p.status == "running"), None)

    def of_study(self, study: str) -> list[Pilot]:
        """This server's pilots of `study`, newest first (a reloaded dashboard finds its own)."""
        return [p for p in reversed(self.pilots.values()) if p.study == study]

    def start(self, study: str, *, n: int, seed: int, human: str = "greedy", population: tuple[str, ...] = ()) -> Pilot:
        with self._lock:
            if self.running() is not None:
                raise PilotBusy("a pilot is already running on this server; wait for it to finish")
            pilot_id = f"pl_{secrets.token_hex(6)}"
            out = self.settings.data_dir / "pilots" / pilot_id
            pilot = Pilot(pilot_id, study, n, seed, out, human=human, population=population)
            self.pilots[pilot_id] = pilot
        run = asyncio.run_coroutine_threadsafe(self._run(pilot), self._loop)
        self._runs.add(run)
        run.add_done_callback(self._runs.discard)
        return pilot

    async def _run(self, pilot: Pilot) -> None:
        command = [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "pilot",
            "--study",
            pilot.study,
            "--n",
            str(pilot.n),
            "--seed",
            str(pilot.seed),
            "--out",
            str(pilot.out),
            "--json",
            "--studies-dir",
            str(self.settings.studies_dir),
            "--human",
            pilot.human,
            *(f"--population={trait}" for trait in pilot.population),
        ]
        try:
            process = await asyncio.create_subprocess_exec(
                *command, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE
            )
            pilot.process = process
            stdout, stderr = await asyncio.gather(_read_all(process.stdout), self._follow(pilot, process.stderr))
            code = await process.wait()
            if code == 0:
                pilot.result = json.loads(stdout)
                pilot.status, pilot.done = "done", pilot.n
            else:
                pilot.status = "failed"
                pilot.error = _last_lines(stderr) or f"steakhouse pilot exited with {code}"
        except Exception as exc:  # the child could not start or said something unreadable
            pilot.status, pilot.error = "failed", f"{type(exc).__name__}: {exc}"

    async def _follow(self, pilot: Pilot, stream: asyncio.StreamReader | None) -> str:
        """The child's stderr, keeping `pilot.done` at the progress bar's count."""
        text = ""
        if stream is None:
            return text
        while chunk := await stream.read(4096):
            piece = chunk.decode("utf-8", errors="replace")
            text = (text + piece)[-20_000:]
            found = _PROGRESS.findall(piece)
            if found:
                pilot.done = int(found[-1][0])
        return text

    async def stop(self) -> None:
        for pilot in self.pilots.values():
            if pilot.process is not None and pilot.process.returncode is None:
                with contextlib.suppress(ProcessLookupError):
                    pilot.process.terminate()
        for run in list(self._runs):
            with contextlib.suppress(concurrent.futures.CancelledError, Exception):
                await asyncio.wait_for(asyncio.wrap_future(run), 10)


async def _read_all(stream: asyncio.StreamReader | None) -> str:
    return "" if stream is None else (await stream.read()).decode("utf-8", errors="replace")


# A tqdm bar, which the child leaves without a newline: a message printed after it shares its line.
_BAR = re.compile(r"[^\r\n]*?\d+%\|[^|\r\n]*\|[^\]\r\n]*\]")


def _last_lines(text: str, n: int = 5) -> str:
    """The child's last messages on stderr, its progress bars cut out (not the lines they share:
    the cause of a failure is printed right after the bar, on its line)."""
    lines = [line.strip() for line in re.split(r"[\r\n]+", _BAR.sub("", text)) if line.strip()]
    return "\n".join(lines[-n:])


def pilot_problem(slug: str, settings: Settings) -> str | None:
    """Why a pilot of `slug` cannot run, found before starting one (the child would fail after a
    minute with the same reason): its config must be in the studies folder the child reads, and
    some within factor must vary for the analysis to compare anything."""
    from steakhouse.agents.registry import planner_names
    from steakhouse.domain.layout import LayoutError, available_layouts
    from steakhouse.study.check import load_study_dir
    from steakhouse.study.errors import StudyError

    directory = settings.studies_dir
    try:
        layouts = available_layouts(settings.layouts_dir)
        studies = load_study_dir(directory, layout_names=layouts, planner_names=planner_names())
    except (StudyError, LayoutError, OSError) as exc:
        return f"the study configs in {directory} do not load: {exc}"
    config = next((c.config for c in studies if c.config.slug == slug), None)
    if config is None:
        return (
            f"study {slug!r} is not in {directory}, where the pilot's own server reads its studies "
            "(a config loaded from the dashboard only lives in the database)"
        )
    levels = {"planner": config.factors.planner, "layout": config.factors.layout}
    if all(len(found) < 2 for found in levels.values()):
        fixed = ", ".join(f"{name} = {found[0]!r}" for name, found in levels.items())
        return f"study {slug!r} varies neither planner nor layout ({fixed}): a pilot has nothing to compare"
    return None
