"""The episode pool behind `steakhouse power`: model participants playing a study's conditions
headless, with the study's own trial parameters, on every core.

How a participant's traits carry across its trials: a participant's trait is its noise level
(bots/mind.py), drawn once per participant from `noise_levels(mean)` — a handful of equally
likely levels spread around the mean. The pool holds, for every condition (planner × layout)
and every level, `per_level` episodes, each played by a fresh model participant with that noise
level and its own seed. A simulated participant of a simulated study (analysis/power.py) draws
its level once and then one episode per condition *from that level's episodes*, so its trials
share its trait and the within-subject correlation the repeated-measures ANOVA exploits is the
one the model produces; what differs between its trials beyond the trait (seeds, the robot's
rollouts, path tie-breaks) is what differs between a person's trials beyond their disposition.

Each episode is `bots/headless.py`: the server's trial state machine with the study's layout,
planner and planner parameters, FOV, kb_delay, horizon and time limit (converted to ticks at
the study's tick rate), minus sockets and the wall clock (the planner always finishes its
decision). The model has no learning or fatigue, so the counterbalanced order would not change
an episode; it is not simulated. Practice trials are not analysed and not played.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

from steakhouse.agents.base import RobotPolicy
from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.bots.headless import play_trial
from steakhouse.bots.mind import ModelMind, noise_levels
from steakhouse.domain.layout import Layout
from steakhouse.domain.seeding import make_rng
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.measures import trial_measures
from steakhouse.sim.runner import map_ordered


@dataclass(frozen=True)
class Condition:
    planner: str
    layout: Layout
    params: tuple[tuple[str, Any], ...]  # the study's planner table, sorted
    max_ticks: int  # the horizon, or the time limit in ticks when that comes first

    @property
    def key(self) -> tuple[str, str]:
        return (self.planner, self.layout.name)


@dataclass(frozen=True)
class PowerDesign:
    """A study as the headless engine plays it (plain, picklable)."""

    study: str
    conditions: tuple[Condition, ...]
    fov_degrees: float = 120.0
    kb_delay: int = 3
    noise: float = 0.1

    @property
    def levels(self) -> tuple[float, ...]:
        return noise_levels(self.noise)


@dataclass(frozen=True)
class Episode:
    condition: tuple[str, str]  # (planner, layout name)
    level: int  # index into PowerDesign.levels
    seed: int
    measures: dict[str, Any]


def trial_ticks(horizon: int, time_limit_s: float | None, tick_hz: float) -> int:
    """A trial's length limit in ticks: its horizon, or its time limit at the study's rate."""
    if time_limit_s is None:
        return horizon
    return max(1, min(horizon, int(time_limit_s * tick_hz)))


@cache
def _kitchen(layout: Layout, fov_degrees: float, kb_delay: int) -> Kitchen:
    # As the server builds a trial's kitchen (planner_pool.build_kitchen): kb_delay 0 is 1.
    return kitchen(layout, FovConfig(degrees=fov_degrees), kb_delay)


@cache
def _policy(condition: Condition, fov_degrees: float, kb_delay: int) -> RobotPolicy:
    return make_policy(condition.planner, _kitchen(condition.layout, fov_degrees, kb_delay), dict(condition.params))


def play_episode(design: PowerDesign, index: int, level: int, seed: int) -> Episode:
    """One episode of condition `index` by a participant with noise level `level` (a worker's job)."""
    condition = design.conditions[index]
    k = _kitchen(condition.layout, design.fov_degrees, design.kb_delay)
    mind = ModelMind(k, make_rng(seed, "participant", 1), design.levels[level])
    trial = play_trial(
        k, _policy(condition, design.fov_degrees, design.kb_delay), mind, seed=seed, max_ticks=condition.max_ticks
    )
    return Episode(condition.key, level, seed, trial_measures(trial.rows))


def episode_jobs(design: PowerDesign, per_level: int, seed: int) -> list[tuple[int, int, int]]:
    """(condition index, level, seed) for every episode of the pool; distinct seeds."""
    if per_level < 1:
        raise ValueError(f"need at least one episode per condition and level, got {per_level}")
    levels = len(design.levels)
    return [
        (c, level, seed + (c * levels + level) * per_level + j)
        for c in range(len(design.conditions))
        for level in range(levels)
        for j in range(per_level)
    ]


def build_pool(
    design: PowerDesign,
    *,
    per_level: int,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[Episode], None] | None = None,
) -> list[Episode]:
    """Every episode of the pool, in job order; on `workers` local processes (default: every
    core) or on the Dask cluster at `scheduler` (sim/sweep.py)."""
    jobs = episode_jobs(design, per_level, seed)
    for c in range(len(design.conditions)):
        _policy(design.conditions[c], design.fov_degrees, design.kb_delay)  # fail fast on a bad planner
    return map_ordered(
        play_episode,
        [(design, *job) for job in jobs],
        workers=workers or os.cpu_count() or 1,
        scheduler=scheduler,
        progress=progress,
    )


def by_condition(episodes: Sequence[Episode]) -> dict[tuple[str, ...], dict[int, list[dict[str, Any]]]]:
    """The pool as condition → level → the episodes' measures."""
    pool: dict[tuple[str, ...], dict[int, list[dict[str, Any]]]] = {}
    for e in episodes:
        pool.setdefault(e.condition, {}).setdefault(e.level, []).append(e.measures)
    return pool
