"""The participant pool behind `steakhouse power`: simulated people who differ from each other,
each playing every condition of a study.

A pool participant draws its traits once from a population (agents/humans/: a human model and,
per trait, a normal mean and sd cut to the trait's range) and keeps them for all its trials, so
its cells share its disposition and correlate as a real participant's do. It also draws its own
*response to the planner*: for each `response` trait, an offset r ~ N(0, sd) that moves the trait
by +r/2 in its trials with the `responding` planner and by -r/2 with the others (cut to the
range). The offsets average zero: the model gives no planner an advantage on average (the robot
alone makes the effect); they make the planner effect differ between participants, as it does
between people.

Each trial is an engine episode (sim/episode.py) of the study's layout, planner and planner
parameters, FOV, kb_delay and length limit (the horizon, or the time limit in ticks at the
study's tick rate), with the participant's simulated human and its own seed; the robot's model
of the human is the planner's as always. The model has no learning or fatigue, so the
counterbalanced order would not change an episode; it is not simulated. Practice trials are not
played. Episodes are farmed out with `sim.runner.map_ordered` (a Dask cluster with --workers or
--scheduler), results in job order, so a pool is a pure function of (design, size, seed).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from steakhouse.agents.humans import HumanSpec, Population, Trait, make_human, model_params
from steakhouse.domain.layout import Layout
from steakhouse.domain.seeding import make_rng
from steakhouse.perception.fov import FovConfig
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import RunConfig, episode_jobs, map_ordered, run_one

# The default people of `steakhouse power` (chosen for the ICC they give, docs/results/power.md):
# they see with their own FOV width and acknowledge with their own delay, around the robot's
# model of 120 degrees and 3 ticks, and respond to the FOV-aware planner each in their own way
# (how closely they track the robot changes with it, here through their delay).
DEFAULT_POPULATION = Population("mismatch", (Trait("fov_degrees", 120.0, 30.0), Trait("kb_delay", 3.0, 2.0)))
DEFAULT_RESPONSE: tuple[Trait, ...] = (Trait("kb_delay", 0.0, 2.0),)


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
    """A study as the engine plays it, and the people who play it (plain, picklable)."""

    study: str
    conditions: tuple[Condition, ...]
    fov_degrees: float = 120.0
    kb_delay: int = 3
    population: Population = DEFAULT_POPULATION
    response: tuple[Trait, ...] = DEFAULT_RESPONSE  # mean ignored: offsets are N(0, sd)
    responding: str = "fov_aware"  # the planner the response offsets point to

    def __post_init__(self) -> None:
        declared = model_params(self.population.model)
        for trait in self.response:
            if trait.name not in declared:
                known = ", ".join(declared) or "none"
                raise ValueError(
                    f"planner response: {self.population.model!r} has no trait {trait.name!r} (its traits: {known})"
                )
            if not trait.sd >= 0:
                raise ValueError(f"planner response: sd of {trait.name} must be >= 0, got {trait.sd}")

    def describe(self) -> dict[str, Any]:
        """Which people played: for the JSON and the printed header."""
        return {
            **self.population.describe(),
            "planner_response": {"planner": self.responding, **{t.name: {"sd": t.sd} for t in self.response}},
        }


@dataclass(frozen=True)
class PoolParticipant:
    """One simulated person: its human per planner, and its measures per condition."""

    index: int
    humans: Mapping[str, HumanSpec]
    cells: dict[tuple[str, ...], dict[str, Any]] = field(default_factory=dict)


def trial_ticks(horizon: int, time_limit_s: float | None, tick_hz: float) -> int:
    """A trial's length limit in ticks: its horizon, or its time limit at the study's rate."""
    if time_limit_s is None:
        return horizon
    return max(1, min(horizon, int(time_limit_s * tick_hz)))


def _with_trait(spec: HumanSpec, name: str, value: float) -> HumanSpec:
    param = model_params(spec.name)[name]
    x = float(np.clip(value, param.low, param.high))
    return make_human(spec.name, {**spec.params_dict, name: round(x) if param.kind is int else x})


def participant_humans(design: PowerDesign, index: int, seed: int) -> dict[str, HumanSpec]:
    """Participant `index`'s simulated human under each planner of the study (drawn once)."""
    rng = make_rng(seed, "participant", index)
    base = design.population.draw(rng)
    planners = sorted({c.planner for c in design.conditions})
    humans = dict.fromkeys(planners, base)
    for trait in design.response:
        offset = trait.sd * float(rng.standard_normal())
        value = base.params_dict.get(trait.name)
        if value is None:  # "the robot's model's" (mismatch kb_delay) or "never": start from the study's
            value = design.kb_delay if trait.name == "kb_delay" else design.fov_degrees
        for planner in planners:
            sign = 0.5 if planner == design.responding else -0.5
            humans[planner] = _with_trait(humans[planner], trait.name, float(value) + sign * offset)
    return humans


def episode_seed(seed: int, index: int, condition: int) -> int:
    return int(make_rng(seed, "episode", 1_000_003 * index + condition).integers(2**62))


def pool_jobs(design: PowerDesign, size: int, seed: int) -> tuple[list[PoolParticipant], list[tuple[Any, ...]]]:
    """The pool's participants (traits drawn, no measures yet) and `run_one` jobs for every
    participant × condition, participant-major."""
    if size < 2:
        raise ValueError(f"the pool needs at least two participants, got {size}")
    people = [PoolParticipant(i, participant_humans(design, i, seed)) for i in range(size)]
    jobs: list[tuple[Any, ...]] = []
    fov = FovConfig(degrees=design.fov_degrees)
    for person in people:
        for c, cond in enumerate(design.conditions):
            config = RunConfig(
                planner=cond.planner,
                params=cond.params,
                fov=fov,
                kb_delay=max(1, design.kb_delay),
                horizon=cond.max_ticks,
                human=person.humans[cond.planner],
            )
            jobs.extend(episode_jobs([cond.layout], config, 1, episode_seed(seed, person.index, c)))
    return people, jobs


def build_pool(
    design: PowerDesign,
    *,
    size: int,
    seed: int = 0,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[EpisodeResult], None] | None = None,
) -> list[PoolParticipant]:
    """`size` participants, each with its measures in every condition."""
    people, jobs = pool_jobs(design, size, seed)
    results = map_ordered(run_one, jobs, workers=workers, scheduler=scheduler, progress=progress)
    per = len(design.conditions)
    for k, result in enumerate(results):
        person, cond = people[k // per], design.conditions[k % per]
        person.cells[cond.key] = result.summary()
    return people


def as_pool(people: Sequence[PoolParticipant]) -> list[dict[tuple[str, ...], dict[str, Any]]]:
    """The pool as analysis/power.py takes it: per participant, cell -> measures."""
    return [dict(p.cells) for p in people]
