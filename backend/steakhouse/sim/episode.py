"""Headless episodes: the simulated human with a robot policy, from a seed to the end.

The horizon is applied here (outside the environment). Decision timing uses a clock passed in by
the caller (the CLI passes time.perf_counter); the trajectory never depends on it unless a
wall-clock budget is given, so runs replay bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from steakhouse.agents.base import Budget, RobotPolicy
from steakhouse.agents.context import Kitchen
from steakhouse.agents.humans import GREEDY, HumanSpec
from steakhouse.domain.state import chain_digest, initial_state
from steakhouse.sim.lazy_rng import lazy_rng
from steakhouse.sim.measures import trial_measures
from steakhouse.sim.tick import advance


@dataclass
class EpisodeResult:
    layout: str
    planner: str
    seed: int
    timesteps: int
    completed: bool
    robot_actions: int
    human_actions: int
    kb_gap_mean: float
    kb_gap_max: int
    robot_in_fov: int  # ticks the robot stood inside the human's FOV
    human_subtask_changes: int
    decision_ms: list[float] = field(default_factory=list)
    digest: str = ""  # chain_digest over the per-tick digests of the episode
    trajectory: list[dict[str, Any]] | None = None  # the tick rows (Tick.to_row() + robot_info)
    interruptions: int = 0
    interruption_rate: float | None = None  # interruptions per 100 timesteps
    redundant_actions: int = 0

    @property
    def actions(self) -> int:
        """The paper's total low-level actions: both agents' non-stay actions."""
        return self.robot_actions + self.human_actions

    def summary(self) -> dict[str, Any]:
        ms = np.asarray(self.decision_ms) if self.decision_ms else np.zeros(1)
        return {
            "layout": self.layout,
            "planner": self.planner,
            "seed": self.seed,
            "timesteps": self.timesteps,
            "completed": self.completed,
            "robot_actions": self.robot_actions,
            "human_actions": self.human_actions,
            "actions": self.actions,
            "interruptions": self.interruptions,
            "interruption_rate": self.interruption_rate,
            "redundant_actions": self.redundant_actions,
            "kb_gap_mean": round(self.kb_gap_mean, 6),
            "kb_gap_max": self.kb_gap_max,
            "robot_in_fov": self.robot_in_fov,
            "human_subtask_changes": self.human_subtask_changes,
            "decision_ms_p50": round(float(np.percentile(ms, 50)), 4),
            "decision_ms_p95": round(float(np.percentile(ms, 95)), 4),
            "decision_ms_max": round(float(ms.max()), 4),
            "digest": self.digest,
        }


def run_episode(
    kitchen: Kitchen,
    robot: RobotPolicy,
    seed: int,
    *,
    horizon: int | None = None,
    perfect_human: bool = False,
    clock: Callable[[], float] | None = None,
    budget_seconds: float | None = None,
    record: bool = False,
    human: HumanSpec = GREEDY,
) -> EpisodeResult:
    """One episode through the tick core; its measures come from its rows (sim/measures.py).
    `record` keeps the rows (with the robot's decision info) as `trajectory`, for replay.
    `human` is the simulated human (agents/humans/); `kitchen` is the robot's (what its planner
    models), and the human's KB, FOV and KB gap are measured on the human's own perception."""
    layout = kitchen.layout
    horizon = horizon or layout.horizon
    person = human.build(kitchen, perfect_perception=perfect_human)
    perceived = person.kitchen
    state = initial_state(layout)
    mind = person.initial(state)
    memory = robot.initial_memory(state)
    events: tuple = ()
    rows: list[dict[str, Any]] = []
    digests: list[str] = []
    times: list[float] = []
    budget = Budget(seconds=budget_seconds, clock=clock) if budget_seconds else None
    while not state.done and state.tick < horizon:
        # lazy_rng: make_rng's very generator, built only if drawn from (most human moves and
        # many robot decisions draw nothing, and building one costs more than a greedy tick).
        h_action, mind = person.act(mind, state, lazy_rng(seed, "human", state.tick))
        t0 = clock() if clock else 0.0
        decision = robot.decide(state, memory, events, lazy_rng(seed, "robot", state.tick), budget)
        if clock:
            times.append((clock() - t0) * 1000.0)
        memory = decision.memory
        tick = advance(
            perceived,
            state,
            mind.kb,
            (h_action, decision.action),
            human_subtask=mind.subtask,
            interrupt=mind.interrupted,
            perfect_kb=perfect_human,
        )
        state, events, mind = tick.state, tick.events, replace(mind, kb=tick.kb)
        row = tick.to_row()
        if record:
            row["robot_info"] = decision.info
        rows.append(row)
        digests.append(tick.digest)
    m = trial_measures(rows)
    return EpisodeResult(
        layout=layout.name,
        planner=robot.name,
        seed=seed,
        timesteps=m["timesteps"],
        completed=m["completed"],
        robot_actions=m["robot_actions"],
        human_actions=m["human_actions"],
        kb_gap_mean=m["kb_gap_mean"] or 0.0,
        kb_gap_max=m["kb_gap_max"] or 0,
        robot_in_fov=m["robot_in_fov_ticks"],
        human_subtask_changes=m["subtask_changes"],
        decision_ms=times,
        digest=chain_digest(digests),
        trajectory=rows if record else None,
        interruptions=m["interruptions"],
        interruption_rate=m["interruption_rate"],
        redundant_actions=m["redundant_actions"],
    )
