"""Headless episodes: the simulated human with a robot policy, from a seed to the end.

The horizon is applied here (outside the environment). Decision timing uses a clock passed in by
the caller (the CLI passes time.perf_counter); the trajectory never depends on it unless a
wall-clock budget is given, so runs replay bit for bit.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from steakhouse.agents.base import Budget, RobotPolicy
from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import GreedyHuman
from steakhouse.domain.rules import step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import Action, WorldState, initial_state


def state_digest(state: WorldState) -> str:
    """A stable hash of a state (Python's hash() is salted per process)."""
    return hashlib.sha256(json.dumps(state.to_dict(), sort_keys=True).encode()).hexdigest()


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
    digest: str = ""  # hash over every state of the episode
    trajectory: list[dict[str, Any]] | None = None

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
) -> EpisodeResult:
    layout = kitchen.layout
    horizon = horizon or layout.horizon
    human = GreedyHuman(kitchen, perfect_perception=perfect_human)
    state = initial_state(layout)
    mind = human.initial(state)
    memory = robot.initial_memory(state)
    events: tuple = ()
    digest = hashlib.sha256()
    gaps: list[int] = []
    times: list[float] = []
    robot_actions = human_actions = in_fov = changes = 0
    last_subtask: str | None = None
    trajectory: list[dict[str, Any]] | None = [] if record else None
    budget = Budget(seconds=budget_seconds, clock=clock) if budget_seconds else None
    while not state.done and state.tick < horizon:
        h_action, mind = human.act(mind, state, make_rng(seed, "human", state.tick))
        if last_subtask is not None and mind.subtask != last_subtask:
            changes += 1
        last_subtask = mind.subtask
        t0 = clock() if clock else 0.0
        decision = robot.decide(state, memory, events, make_rng(seed, "robot", state.tick), budget)
        if clock:
            times.append((clock() - t0) * 1000.0)
        memory = decision.memory
        if trajectory is not None:
            trajectory.append(
                {"state": state.to_dict(), "human": h_action.label, "robot": decision.action.label,
                 "subtask": mind.subtask, "info": decision.info}
            )
        state, events = step(layout, state, (h_action, decision.action))
        mind = human.observe(mind, state, events)
        robot_actions += decision.action != Action.STAY
        human_actions += h_action != Action.STAY
        gap = kitchen.knowledge.gap(mind.kb, state)
        gaps.append(gap)
        in_fov += kitchen.knowledge.fov.visible(state.human.pos, state.human.facing, state.robot.pos)
        digest.update(state_digest(state).encode())
    return EpisodeResult(
        layout=layout.name,
        planner=robot.name,
        seed=seed,
        timesteps=state.tick,
        completed=state.done,
        robot_actions=robot_actions,
        human_actions=human_actions,
        kb_gap_mean=float(np.mean(gaps)) if gaps else 0.0,
        kb_gap_max=max(gaps, default=0),
        robot_in_fov=in_fov,
        human_subtask_changes=changes,
        decision_ms=times,
        digest=digest.hexdigest(),
        trajectory=trajectory,
    )
