"""Robot decisions in worker processes, so a planner never blocks the event loop or other trials.

Each decision is a pure function of its inputs (agents/base.py), so a worker only needs the
static kitchen and policy, which it builds once per `PolicySpec` and caches. The server keeps
each trial's planner memory and sends it with every request. Workers are spawned (not forked:
the server process has threads and open database connections).

Budget: the planner gets `Budget(seconds, clock=time.perf_counter)` with seconds = the study's
per-decision budget, cut to what is left before the trial's deadline (an absolute
time.monotonic() value, the same clock in every process on one machine). A request that waited
in the queue past its deadline is answered at once with `None`: the tick it was for is gone.
"""

from __future__ import annotations

import asyncio
import json
import logging
import multiprocessing
import os
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from steakhouse.agents.base import Budget, RobotPolicy
from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.perception.fov import FovConfig
from steakhouse.server.game.trial_runner import DecisionRequest, DecisionResult

log = logging.getLogger(__name__)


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
        params = self.params
        value = params.get("budget_ms")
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
        return kitchen(layout, FovConfig(degrees=spec.fov_degrees), max(1, spec.kb_delay))


@cache
def _policy(spec: PolicySpec) -> RobotPolicy:
    return make_policy(spec.planner, build_kitchen(spec), spec.params)


def _warm(specs: tuple[PolicySpec, ...]) -> None:
    """Worker initializer: build the known kitchens and policies before the first trial."""
    for spec in specs:
        try:
            _policy(spec)
        except Exception:  # a bad spec fails again, loudly, on its first decision
            continue


def decide(
    spec: PolicySpec, request: DecisionRequest, budget_s: float | None, deadline: float
) -> DecisionResult | None:
    """Runs in a worker. `deadline` is absolute, on time.monotonic()."""
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        return None
    policy = _policy(spec)
    seconds = min(budget_s, remaining) if budget_s else remaining
    start = time.perf_counter()
    memory = policy.initial_memory(request.state) if request.fresh_memory else request.memory
    decision = policy.decide(
        request.state,
        memory,
        request.events,
        make_rng(request.seed, "robot", request.tick),
        Budget(seconds=seconds, clock=time.perf_counter),
    )
    elapsed_ms = (time.perf_counter() - start) * 1000.0
    return DecisionResult(request.tick, decision.action, decision.memory, dict(decision.info), elapsed_ms)


def _prepare(spec: PolicySpec) -> str | None:
    """Build (and cache) the policy in a worker: None, or why the planner cannot start. The
    short sleep spreads one `prepare`'s calls over the workers instead of one idle worker
    taking them all."""
    try:
        _policy(spec)
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    time.sleep(0.02)
    return None


class PlannerConfigError(ValueError):
    pass


def default_workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


class PlannerPool:
    """A process pool for decisions; recreated if a worker dies."""

    def __init__(self, workers: int | None = None, warm: tuple[PolicySpec, ...] = ()) -> None:
        self.workers = workers or default_workers()
        self.warm = warm  # built by every worker when it starts (set before start())
        self._checked: dict[PolicySpec, str | None] = {}  # spec -> why it cannot start, or None
        self._executor: ProcessPoolExecutor | None = None
        self.restarts = 0

    def _make(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_warm,
            initargs=(self.warm,),
        )

    def start(self) -> None:
        if self._executor is None:
            self._executor = self._make()

    async def ready(self) -> None:
        """Wait until every worker has started and built the warm specs (checking each)."""
        self.start()
        assert self._executor is not None
        loop = asyncio.get_running_loop()
        await asyncio.gather(
            *(loop.run_in_executor(self._executor, time.sleep, 0.05) for _ in range(self.workers))
        )
        for spec in self.warm:
            self._checked[spec] = await loop.run_in_executor(self._executor, _prepare, spec)

    def problems(self) -> dict[PolicySpec, str]:
        """Specs checked so far whose planner cannot start, and why."""
        return {spec: problem for spec, problem in self._checked.items() if problem}

    async def prepare(self, spec: PolicySpec) -> None:
        """Make sure the trial's policy is built in every worker before its first tick, so the
        first decisions are not late. Raises PlannerConfigError when the planner cannot start
        (e.g. parameters it does not take)."""
        if spec not in self._checked:
            self.start()
            assert self._executor is not None
            loop = asyncio.get_running_loop()
            answers = await asyncio.gather(
                *(loop.run_in_executor(self._executor, _prepare, spec) for _ in range(self.workers))
            )
            self._checked[spec] = next((a for a in answers if a), None)
        problem = self._checked[spec]
        if problem:
            raise PlannerConfigError(problem)

    def submit(
        self, spec: PolicySpec, request: DecisionRequest, budget_s: float | None, deadline: float
    ) -> asyncio.Future[DecisionResult | None]:
        self.start()
        assert self._executor is not None
        try:
            cf: Future[DecisionResult | None] = self._executor.submit(decide, spec, request, budget_s, deadline)
        except BrokenProcessPool:
            self._restart()
            assert self._executor is not None
            cf = self._executor.submit(decide, spec, request, budget_s, deadline)
        return asyncio.wrap_future(cf)

    def note_failure(self, exc: BaseException) -> None:
        """Called with a decision's exception: a dead worker breaks the pool, so replace it
        (once: every trial waiting on the broken pool reports the same failure)."""
        if isinstance(exc, BrokenProcessPool) and getattr(self._executor, "_broken", True):
            self._restart()

    def _restart(self) -> None:
        log.error("planner pool broken (a worker died); starting a new one")
        old, self._executor = self._executor, self._make()
        self.restarts += 1
        if old is not None:
            old.shutdown(wait=False, cancel_futures=True)

    def shutdown(self) -> None:
        """Stop the workers, waiting for them (a decision in progress ends within its budget), so
        none is left behind and the pool's semaphores are released."""
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None
