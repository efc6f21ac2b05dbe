"""Batches of headless episodes and their summary: the engine behind `steakhouse simulate` and
`steakhouse experiment paper-table`.

`run_many` runs `runs` episodes per layout with seeds seed, seed+1, …, the same seeds on every
layout (and for every planner, when the caller compares planners), so results pair up by
(layout, seed). Kitchens and policies are built once per layout before any episode runs, so a bad
planner name or parameter fails at once. With `workers > 1` (or a Dask `scheduler`) episodes run
on a Dask cluster (sim/sweep.py); results come back in the same order and are identical, since an
episode is a pure function of its seed (unless a wall-clock budget is given).

`summarise` groups results (by layout and planner, by default) into mean ± sd rows and
`format_table` prints them. Timing uses the clock the caller passes in (the CLI passes
time.perf_counter); this module never reads a clock itself.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from typing import Any, TypeVar

import numpy as np

from steakhouse.agents.base import RobotPolicy
from steakhouse.agents.context import kitchen
from steakhouse.agents.humans import GREEDY, HumanSpec
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import Layout
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.episode import EpisodeResult, run_episode
from steakhouse.sim.sweep import run_jobs

Clock = Callable[[], float]
T = TypeVar("T")


@dataclass(frozen=True)
class RunConfig:
    """Everything about a batch except the layouts and seeds (hashable, picklable)."""

    planner: str
    params: tuple[tuple[str, Any], ...] = ()  # sorted (key, value) pairs, see make_config
    fov: FovConfig = field(default_factory=FovConfig)
    kb_delay: int = 3
    horizon: int | None = None  # None: each layout's own horizon
    perfect_human: bool = False
    budget_seconds: float | None = None  # per decision; needs a clock; breaks bit-for-bit replay
    human: HumanSpec = GREEDY  # the simulated human (agents/humans/); the robot's model is unchanged

    @property
    def params_dict(self) -> dict[str, Any]:
        return dict(self.params)

    def describe(self, layout: Layout) -> dict[str, Any]:
        """The settings of a run, for JSON rows next to the EpisodeResult summary."""
        return {
            "params": self.params_dict,
            "fov_degrees": self.fov.degrees,
            "fov_range": self.fov.range,
            "occlusion": self.fov.occlusion,
            "kb_delay": self.kb_delay,
            "horizon": self.horizon or layout.horizon,
            "perfect_human": self.perfect_human,
            **self.human.describe(),
        }


def make_config(
    planner: str,
    params: Mapping[str, Any] | None = None,
    *,
    fov: FovConfig | None = None,
    kb_delay: int = 3,
    horizon: int | None = None,
    perfect_human: bool = False,
    budget_seconds: float | None = None,
    human: HumanSpec = GREEDY,
) -> RunConfig:
    if kb_delay < 1:
        raise ValueError(f"kb_delay must be >= 1, got {kb_delay}")
    if horizon is not None and horizon < 1:
        raise ValueError(f"horizon must be >= 1, got {horizon}")
    if budget_seconds is not None and budget_seconds <= 0:
        raise ValueError(f"budget must be positive, got {budget_seconds}")
    return RunConfig(
        planner=planner,
        params=tuple(sorted((params or {}).items())),
        fov=fov or FovConfig(),
        kb_delay=kb_delay,
        horizon=horizon,
        perfect_human=perfect_human,
        budget_seconds=budget_seconds,
        human=human,
    )


def _policy(layout: Layout, config: RunConfig) -> RobotPolicy:
    # The simulated human is no part of the robot: one policy serves every human of a sweep.
    return _robot_policy(layout, replace(config, human=GREEDY))


@lru_cache(maxsize=32)
def _robot_policy(layout: Layout, config: RunConfig) -> RobotPolicy:
    # One policy per (layout, config) and process: policies hold only static tables.
    return make_policy(config.planner, kitchen(layout, config.fov, config.kb_delay), config.params_dict)


def run_one(
    layout: Layout, config: RunConfig, seed: int, clock: Clock | None = None, record: bool = False
) -> EpisodeResult:
    """One episode (also the unit of work a worker process runs)."""
    return run_episode(
        kitchen(layout, config.fov, config.kb_delay),
        _policy(layout, config),
        seed,
        horizon=config.horizon,
        perfect_human=config.perfect_human,
        clock=clock,
        budget_seconds=config.budget_seconds,
        record=record,
        human=config.human,
    )


def run_many(
    layouts: Sequence[Layout],
    planner: str | RunConfig,
    runs: int,
    seed: int,
    params: Mapping[str, Any] | None = None,
    *,
    clock: Clock | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[EpisodeResult], None] | None = None,
    **config: Any,
) -> list[EpisodeResult]:
    """`runs` episodes per layout, seeds seed … seed+runs-1, layout-major order.

    `planner` is a planner name (then `params` and the keyword options of make_config apply) or a
    ready RunConfig. `clock` times each decision (must be picklable with workers > 1 or a
    scheduler, e.g. time.perf_counter). `progress` is called with each finished episode, in
    completion order.
    """
    cfg = planner if isinstance(planner, RunConfig) else make_config(planner, params, **config)
    jobs = episode_jobs(layouts, cfg, runs, seed, clock)
    return map_ordered(run_one, jobs, workers=workers, scheduler=scheduler, progress=progress)


def episode_jobs(
    layouts: Sequence[Layout], cfg: RunConfig, runs: int, seed: int, clock: Clock | None = None
) -> list[tuple[Layout, RunConfig, int, Clock | None]]:
    """The `run_one` arguments of run_many's episodes, checked before any runs (several batches
    can then go to one sweep: `map_ordered(run_one, jobs_a + jobs_b, ...)`)."""
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    if not layouts:
        raise ValueError("no layouts to run")
    if cfg.budget_seconds is not None and clock is None:
        raise ValueError("a time budget needs a clock")
    for layout in layouts:
        _policy(layout, cfg)  # fail fast on an unknown planner or a bad parameter
    return [(layout, cfg, s, clock) for layout in layouts for s in range(seed, seed + runs)]


def map_ordered(
    fn: Callable[..., T],
    jobs: Sequence[tuple[Any, ...]],
    *,
    workers: int,
    progress: Callable[[T], None] | None = None,
    scheduler: str | None = None,
) -> list[T]:
    """`fn(*job)` for every job, results in job order: here when `workers` <= 1, else on a local
    Dask cluster of `workers` processes, or on the existing cluster at `scheduler`
    (tcp://HOST:PORT); sim/sweep.py says how. `fn` and the jobs must pickle. `progress` gets
    each result as it comes, in completion order."""
    return run_jobs(fn, jobs, workers=workers, scheduler=scheduler, progress=progress)


# --- summaries -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Summary:
    """Mean ± sd (sample sd; 0 for a single run) of one group of episodes."""

    layout: str
    planner: str
    runs: int
    completed: int
    timesteps_mean: float
    timesteps_sd: float
    robot_actions_mean: float
    human_actions_mean: float
    actions_mean: float  # robot + human non-stay actions (the paper's total low-level actions)
    actions_sd: float
    kb_gap_mean: float
    kb_gap_sd: float
    interruptions_mean: float
    interruptions_sd: float
    redundant_actions_mean: float
    decision_ms_p50: float  # over every decision of the group, not a mean of episode medians
    decision_ms_p95: float

    @property
    def completion_rate(self) -> float:
        return self.completed / self.runs

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "completion_rate": self.completion_rate}


def _mean_sd(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0


def summarise(results: Iterable[EpisodeResult], by: Sequence[str] = ("layout", "planner")) -> list[Summary]:
    """Group by the given EpisodeResult fields ("layout", "planner"); groups in first-seen order.
    A field not grouped by reads "all" (e.g. by=("planner",) gives one row per planner)."""
    for name in by:
        if name not in ("layout", "planner"):
            raise ValueError(f"can only group by layout and planner, not {name!r}")
    groups: dict[tuple[str, ...], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault(tuple(getattr(r, k) for k in by), []).append(r)
    rows = []
    for key, group in groups.items():
        named = dict(zip(by, key, strict=True))
        ms = np.concatenate([np.asarray(r.decision_ms, dtype=float) for r in group])
        t_mean, t_sd = _mean_sd([r.timesteps for r in group])
        g_mean, g_sd = _mean_sd([r.kb_gap_mean for r in group])
        a_mean, a_sd = _mean_sd([r.actions for r in group])
        i_mean, i_sd = _mean_sd([r.interruptions for r in group])
        rows.append(
            Summary(
                layout=named.get("layout", "all"),
                planner=named.get("planner", "all"),
                runs=len(group),
                completed=sum(r.completed for r in group),
                timesteps_mean=t_mean,
                timesteps_sd=t_sd,
                robot_actions_mean=float(np.mean([r.robot_actions for r in group])),
                human_actions_mean=float(np.mean([r.human_actions for r in group])),
                actions_mean=a_mean,
                actions_sd=a_sd,
                kb_gap_mean=g_mean,
                kb_gap_sd=g_sd,
                interruptions_mean=i_mean,
                interruptions_sd=i_sd,
                redundant_actions_mean=float(np.mean([r.redundant_actions for r in group])),
                decision_ms_p50=float(np.percentile(ms, 50)) if ms.size else 0.0,
                decision_ms_p95=float(np.percentile(ms, 95)) if ms.size else 0.0,
            )
        )
    return rows


def format_table(rows: Sequence[Summary]) -> str:
    """A plain-text table, one line per summary row."""
    header = (
        "layout",
        "planner",
        "runs",
        "timesteps",
        "actions",
        "completed",
        "kb gap",
        "interruptions",
        "decision ms p50/p95",
    )
    body = [
        (
            r.layout,
            r.planner,
            str(r.runs),
            f"{r.timesteps_mean:.1f} ± {r.timesteps_sd:.1f}",
            f"{r.actions_mean:.1f} ± {r.actions_sd:.1f}",
            f"{100 * r.completion_rate:.0f}%",
            f"{r.kb_gap_mean:.3f} ± {r.kb_gap_sd:.3f}",
            f"{r.interruptions_mean:.1f} ± {r.interruptions_sd:.1f}",
            f"{r.decision_ms_p50:.2f} / {r.decision_ms_p95:.2f}",
        )
        for r in rows
    ]
    widths = [max(len(row[i]) for row in (header, *body)) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in (header, *body)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


__all__ = [
    "RunConfig",
    "Summary",
    "episode_jobs",
    "format_table",
    "make_config",
    "map_ordered",
    "run_many",
    "run_one",
    "summarise",
]
