"""Robot decisions in worker processes, so a planner never blocks the event loop or other trials.

Each decision is a pure function of its inputs (agents/base.py), so a worker only needs the
static kitchen and policy, which it builds once per `PolicySpec` and caches. The server keeps
each trial's planner memory and sends it with every request. Workers are spawned (not forked:
the server process has threads and open database connections).

Why not concurrent.futures.ProcessPoolExecutor: it moves every call through two helper threads
in the server process, and each hand-over costs the tick loop a GIL switch (measured: about 0.3
ms of server CPU per decision and sub-millisecond stalls per tick). Here each worker has one
pipe; the event loop writes requests itself and reads answers with `add_reader`, no threads.
At most two requests are in a worker's pipe; the rest wait in the server, where a request whose
deadline passed is answered `None` without being sent.

Budget: the planner gets `Budget(seconds, clock=time.perf_counter)` with seconds = the study's
per-decision budget, cut to what is left before the trial's deadline (an absolute
time.monotonic() value, the same clock in every process on one machine). A request that reaches
a worker after its deadline is answered `None` at once: the tick it was for is gone.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import logging
import math
import multiprocessing
import os
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from functools import cache
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any

from steakhouse.agents.base import Budget, RobotPolicy
from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.gc_policy import tune_gc_for_planning
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.perception.fov import FovConfig
from steakhouse.server.game.fallback_stats import FallbackStats
from steakhouse.server.game.trial_runner import DecisionRequest, DecisionResult

log = logging.getLogger(__name__)

PIPELINE_DEPTH = 2  # requests in one worker's pipe at once
# Workers run at a lower CPU priority than the server: with as many workers as cores, a
# worker's decision would otherwise hold the core the tick loop needs when it wakes (every
# participant's frame late), while a decision that runs a little later still has its budget.
# 10: the kernel gives a worker about a tenth of the server's share when both want a core.
WORKER_NICE = 10


@dataclass(frozen=True, slots=True)
class PolicySpec:
    """Everything static about one trial's robot: the worker's cache key."""

    layout: str
    layouts_dir: str | None
    fov_degrees: float
    kb_delay: int
    planner: str
    params_json: str  # canonical JSON of the planner parameters

    @classmethod
    def of(
        cls,
        *,
        layout: str,
        layouts_dir: Path | None,
        fov_degrees: float,
        kb_delay: int,
        planner: str,
        params: dict[str, Any],
    ) -> PolicySpec:
        return cls(
            layout=layout,
            layouts_dir=str(layouts_dir) if layouts_dir else None,
            fov_degrees=float(fov_degrees),
            kb_delay=int(kb_delay),
            planner=planner,
            params_json=json.dumps(params, sort_keys=True, separators=(",", ":")),
        )

    @property
    def params(self) -> dict[str, Any]:
        return dict(json.loads(self.params_json))

    def budget_seconds(self) -> float | None:
        """The study's per-decision budget, if its planner parameters give one."""
        return _budget_seconds(self.params_json)


@cache
def _budget_seconds(params_json: str) -> float | None:
    # Asked at every tick of every trial: parsed once per parameter set.
    value = json.loads(params_json).get("budget_ms")
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value) / 1000.0
    return None


_BUILD_LOCK = threading.Lock()


def build_kitchen(spec: PolicySpec) -> Kitchen:
    """The trial's kitchen (cached). Serialised: trials starting together in worker threads
    would otherwise each build the same tables at once, holding the GIL the tick loop needs."""
    layout = resolve_layout(spec.layout, Path(spec.layouts_dir) if spec.layouts_dir else None)
    with _BUILD_LOCK:
        # kb_delay 0 means "acknowledge at once"; the KB model counts ticks in view, so 1 is that.
        return kitchen(layout, FovConfig(degrees=spec.fov_degrees), spec.kb_delay)


# -- the worker process ------------------------------------------------------------------------
@cache
def _policy(spec: PolicySpec) -> RobotPolicy:
    return make_policy(spec.planner, build_kitchen(spec), spec.params)


def _prepare(spec: PolicySpec) -> str | None:
    """Build (and cache) the policy: None, or why the planner cannot start."""
    try:
        _policy(spec)
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def decide(
    spec: PolicySpec, request: DecisionRequest, budget_s: float | None, deadline: float
) -> DecisionResult | None:
    """One decision (in a worker). `deadline` is absolute, on time.monotonic(); an infinite one
    (a pilot's simulated clock, sim_clock.py) means no time budget at all: the planner finishes
    its rollouts, as in `simulate`, whatever the machine's load."""
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        return None
    policy = _policy(spec)
    budget = None
    if not math.isinf(deadline):
        budget = Budget(seconds=min(budget_s, remaining) if budget_s else remaining, clock=time.perf_counter)
    start = time.perf_counter()
    memory = policy.initial_memory(request.state) if request.fresh_memory else request.memory
    decision = policy.decide(
        request.state, memory, request.events, make_rng(request.seed, "robot", request.tick), budget
    )
    elapsed_ms = (time.perf_counter() - start) * 1000.0
    return DecisionResult(request.tick, decision.action, decision.memory, dict(decision.info), elapsed_ms)


def worker_main(conn: Connection, warm: tuple[PolicySpec, ...], nice: int = WORKER_NICE) -> None:
    """A worker's whole life: build the warm specs, say ready, answer requests until None."""
    tune_gc_for_planning()  # the process does nothing but plan (agents/gc_policy.py)
    with contextlib.suppress(OSError):
        os.nice(nice)
    problems = {spec: problem for spec in warm if (problem := _prepare(spec))}
    conn.send(("ready", None, problems))
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        kind, job_id, *args = message
        try:
            answer: Any = decide(*args) if kind == "decide" else _prepare(*args)
            conn.send((job_id, "ok", answer))
        except Exception as exc:  # a planner bug fails this decision, not the worker
            conn.send((job_id, "error", f"{type(exc).__name__}: {exc}"[:500]))


# -- the server side ---------------------------------------------------------------------------
class PlannerError(RuntimeError):
    """A decision failed in the worker (the planner raised) or the worker died."""


class PlannerConfigError(ValueError):
    pass


@dataclass
class _Job:
    message: tuple[Any, ...]
    future: asyncio.Future[Any]
    deadline: float | None = None  # decisions only: skipped unsent once it has passed


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection
    ready: asyncio.Future[dict[PolicySpec, str]]
    inflight: dict[int, _Job] = field(default_factory=dict)
    own: deque[_Job] = field(default_factory=deque)  # jobs for this worker only (prepare)
    alive: bool = True


def default_workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


class PlannerPool:
    def __init__(self, workers: int | None = None, warm: tuple[PolicySpec, ...] = (), nice: int = WORKER_NICE) -> None:
        self.workers = workers or default_workers()
        self.nice = nice  # added to the server's niceness in each worker
        self.warm = warm  # built by every worker when it starts (set before start())
        self.restarts = 0
        self.fallbacks = FallbackStats()  # every live trial's robot moves: answered or fallback
        self._ctx = multiprocessing.get_context("spawn")
        self._pool: list[_Worker] = []
        self._backlog: deque[_Job] = deque()
        self._ids = itertools.count()
        self._checked: dict[PolicySpec, str | None] = {}  # spec -> why it cannot start, or None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._closed = False

    # -- lifecycle -------------------------------------------------------------------------
    def start(self) -> None:
        """Spawn the workers (idempotent; call from the event loop)."""
        if self._pool or self._closed:
            return
        self._loop = asyncio.get_running_loop()
        self._pool = [self._spawn() for _ in range(self.workers)]

    def _spawn(self) -> _Worker:
        assert self._loop is not None
        parent, child = self._ctx.Pipe(duplex=True)
        process = self._ctx.Process(target=worker_main, args=(child, self.warm, self.nice), daemon=True, name="planner")
        process.start()
        child.close()  # so the worker's death shows here as end-of-file
        worker = _Worker(process=process, conn=parent, ready=self._loop.create_future())
        self._loop.add_reader(parent.fileno(), self._readable, worker)
        return worker

    async def ready(self) -> None:
        """Wait until every worker has started and built the warm specs."""
        self.start()
        for worker in list(self._pool):
            problems = await worker.ready
            for spec in self.warm:
                self._checked.setdefault(spec, problems.get(spec))

    def problems(self) -> dict[PolicySpec, str]:
        """Specs checked so far whose planner cannot start, and why."""
        return {spec: problem for spec, problem in self._checked.items() if problem}

    async def shutdown(self) -> None:
        """Stop the workers (a decision in progress ends within its budget), failing what waits."""
        self._closed = True
        for worker in self._pool:
            self._retire(worker, PlannerError("the planner pool is shutting down"))
            with contextlib.suppress(OSError, ValueError):
                worker.conn.send(None)
        for worker in self._pool:
            await asyncio.to_thread(worker.process.join, 5.0)
            if worker.process.is_alive():
                worker.process.kill()
            with contextlib.suppress(OSError):
                worker.conn.close()
        for job in self._backlog:
            if not job.future.done():
                job.future.set_exception(PlannerError("the planner pool is shutting down"))
        self._backlog.clear()
        self._pool = []

    # -- requests --------------------------------------------------------------------------
    def submit(
        self, spec: PolicySpec, request: DecisionRequest, budget_s: float | None, deadline: float
    ) -> asyncio.Future[DecisionResult | None]:
        """A decision; the future gets its result, None (too late), or a PlannerError."""
        self.start()
        assert self._loop is not None
        job = _Job(("decide", next(self._ids), spec, request, budget_s, deadline), self._loop.create_future(), deadline)
        self._backlog.append(job)
        self._pump()
        return job.future

    async def prepare(self, spec: PolicySpec) -> None:
        """Make sure the trial's policy is built in every worker before its first tick, so the
        first decisions are not late. Raises PlannerConfigError when the planner cannot start
        (e.g. parameters it does not take)."""
        if spec not in self._checked:
            self.start()
            assert self._loop is not None
            futures = []
            for worker in self._pool:
                job = _Job(("prepare", next(self._ids), spec), self._loop.create_future())
                worker.own.append(job)
                futures.append(job.future)
            self._pump()
            answers = await asyncio.gather(*futures, return_exceptions=True)
            self._checked[spec] = next((str(a) for a in answers if a), None)
        problem = self._checked[spec]
        if problem:
            raise PlannerConfigError(problem)

    def _pump(self) -> None:
        """Send waiting jobs to workers with room in their pipe."""
        now = time.monotonic()
        for worker in self._pool:
            while worker.alive and len(worker.inflight) < PIPELINE_DEPTH:
                job = worker.own.popleft() if worker.own else self._next_job(now)
                if job is None:
                    break
                try:
                    worker.conn.send(job.message)
                except (OSError, ValueError) as exc:
                    job.future.set_exception(PlannerError(f"planner worker unreachable: {exc}"))
                    self._died(worker)
                    break
                worker.inflight[job.message[1]] = job

    def _next_job(self, now: float) -> _Job | None:
        while self._backlog:
            job = self._backlog.popleft()
            if job.future.done():  # cancelled by the tick that no longer needs it
                continue
            if job.deadline is not None and job.deadline <= now:
                job.future.set_result(None)
                continue
            return job
        return None

    def _readable(self, worker: _Worker) -> None:
        try:
            while worker.conn.poll():
                job_id, status, answer = worker.conn.recv()
                if job_id == "ready":
                    if not worker.ready.done():
                        worker.ready.set_result(answer)
                    continue
                job = worker.inflight.pop(job_id, None)
                if job is None or job.future.done():
                    continue
                if status == "ok":
                    job.future.set_result(answer)
                else:
                    job.future.set_exception(PlannerError(answer))
        except (EOFError, OSError):
            self._died(worker)
            return
        self._pump()

    def _retire(self, worker: _Worker, error: Exception) -> None:
        if self._loop is not None and worker.alive:
            with contextlib.suppress(Exception):
                self._loop.remove_reader(worker.conn.fileno())
        worker.alive = False
        for job in [*worker.inflight.values(), *worker.own]:
            if not job.future.done():
                job.future.set_exception(error)
        worker.inflight.clear()
        worker.own.clear()
        if not worker.ready.done():
            worker.ready.set_result({})

    def _died(self, worker: _Worker) -> None:
        if not worker.alive or self._closed:
            return
        process = worker.process
        log.error("planner worker %s died (exit code %s); starting another", process.pid, process.exitcode)
        self._retire(worker, PlannerError("the planner worker died"))
        with contextlib.suppress(OSError):
            worker.conn.close()
        self._pool[self._pool.index(worker)] = self._spawn()
        self.restarts += 1
        self._pump()
