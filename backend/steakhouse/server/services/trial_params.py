"""Everything the game loop needs to run one trial, in one frozen object.

    runtime = trial_runtime(session, trial_id=..., tick_hz_override=settings.tick_hz)

`planner` is the study's planner for the condition (what analyses group by and what runs),
with its `planner_params` from the study config.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from steakhouse.server.services.catalog import config_of
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant, Trial


@dataclass(frozen=True, slots=True)
class TrialRuntime:
    trial_id: str
    participant_id: str
    study_slug: str
    position: int
    practice: bool
    layout: str
    planner: str
    planner_params: dict[str, Any]
    seed: int
    status: str
    last_tick: int | None
    last_state: dict[str, Any] | None
    tick_hz: float
    fov_degrees: float
    kb_delay: int
    # None: use the layout's own horizon.
    horizon: int | None
    time_limit_s: float | None
    disconnect_grace_s: float
    ready_timeout_s: float = 0.0  # 0: no ready step


def trial_runtime(session: Session, *, trial_id: str, tick_hz_override: float | None = None) -> TrialRuntime | None:
    trial = trial_store.get_trial(session, trial_id=trial_id)
    return None if trial is None else runtime_for(trial, tick_hz_override=tick_hz_override)


def runtime_for(trial: Trial, *, tick_hz_override: float | None = None) -> TrialRuntime:
    participant: Participant = trial.participant
    config = config_of(participant.study_version)
    horizon, time_limit = config.horizon, config.time_limit_s
    if trial.practice and config.practice is not None:
        horizon = config.practice.horizon or horizon
        time_limit = config.practice.time_limit_s or time_limit
    return TrialRuntime(
        trial_id=trial.id,
        participant_id=participant.id,
        study_slug=config.slug,
        position=trial.position,
        practice=trial.practice,
        layout=trial.layout,
        planner=trial.planner,
        planner_params=dict(trial.planner_params),
        seed=trial.seed,
        status=trial.status,
        last_tick=trial.last_tick,
        last_state=trial.last_state,
        tick_hz=tick_hz_override or config.tick_hz,
        fov_degrees=config.fov_degrees,
        kb_delay=config.kb_delay,
        horizon=horizon,
        time_limit_s=time_limit,
        disconnect_grace_s=config.disconnect_grace_s,
        ready_timeout_s=config.ready_timeout_s,
    )
