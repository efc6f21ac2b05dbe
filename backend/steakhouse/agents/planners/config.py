"""Typed, documented parameters of the hierarchical planners (fov_aware and baseline).

Every field can be set from a study config's planner table or `--param key=value`; unknown
keys are errors so a typo never silently falls back to a default.
"""

from __future__ import annotations

import difflib
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field


class Rewards(BaseModel):
    """Task-progress rewards used by the abstract search (the paper: e.g. 10 for a washed plate,
    100 for a delivered dish)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    deliver: float = 100.0
    garnish: float = 20.0  # plated steak + garnish = finished dish
    plate_steak: float = 20.0
    wash_done: float = 10.0
    chop_done: float = 10.0
    load_meat: float = 10.0
    load_onion: float = 5.0
    load_plate: float = 5.0
    pickup_clean_plate: float = 5.0


class PlannerConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    n_rollouts: int = Field(
        4, ge=1, le=256, description="trajectories per robot action and believed subtask (plan, stay, then random)"
    )
    rollout_depth: int = Field(
        5,
        ge=1,
        le=32,
        description="length n of each trajectory (a, a1..an-1); >= kb_delay + 1 so that lingering in view "
        "can update the modelled KB",
    )
    explore: float = Field(0.3, ge=0, le=1, description="chance that a continuation step is random rather than planned")
    abstract_depth: int = Field(
        12, ge=1, le=60, description="most subtask completions looked ahead in the abstract search"
    )
    abstract_horizon: int = Field(60, ge=1, le=400, description="timesteps the abstract look-ahead covers")
    gamma: float = Field(0.97, gt=0, le=1, description="discount per timestep")
    step_cost: float = Field(
        0.05,
        ge=0,
        description="cost of one robot move or interact (the paper penalises every step); small against "
        "the discounting of task rewards",
    )
    time_cost: float = Field(0.2, ge=0, description="cost per timestep of a subtask in the abstract search (C)")
    q_estimate: Literal["mean", "max"] = Field(
        "max",
        description="Q(b, a) over the continuation rounds: their mean (the paper's expectation over sampled "
        "trajectories) or their max (the robot's best continuation)",
    )
    kb_gap_cost: float = Field(
        0.0,
        ge=0,
        description="an extension, not the paper's: cost in V(s') per KB variable the modelled human has wrong "
        "at a rolled-out state s' (0 = the paper's V, Eq. 2; the planner fov_aware_kbcost sets 2, the time cost "
        "of a 10-step redundant trip); the baseline's modelled KB is never wrong, so it never pays it",
    )
    stale_subtasks: int = Field(
        1,
        ge=1,
        le=6,
        description="the modelled human's next k subtask choices in the abstract look-ahead are made on its "
        "rolled-out KB (updated only by the stations it reaches), so a stale belief costs the redundant trips it "
        "causes; 1 = the paper (the KB aligns with the world once the next subtask is chosen)",
    )
    plan_margin: float = Field(0.5, ge=0, description="Q gain needed to deviate from the plan's next step")
    belief_threshold: float = Field(0.2, ge=0, lt=1, description="subtasks below this belief are not rolled out")
    belief_floor: float = Field(0.01, gt=0, lt=0.5, description="least belief a feasible subtask keeps")
    belief_prior_mix: float = Field(
        0.7,
        ge=0,
        le=1,
        description="weight of the previous belief vs the motion evidence in the update (the feasibility "
        "prior gates both)",
    )
    fov_degrees: float = Field(120.0, gt=0, le=360, description="the modelled human FOV (fov_aware)")
    kb_delay: int = Field(3, ge=1, description="the modelled acknowledgement delay (fov_aware)")
    budget_ms: float | None = Field(None, gt=0, description="per-decision wall-time budget (needs a caller clock)")
    rewards: Rewards = Rewards()

    @classmethod
    def from_params(cls, params: dict[str, Any] | None) -> PlannerConfig:
        params = params or {}
        unknown = unknown_keys(params, cls)
        if unknown:
            raise ValueError("; ".join(unknown))
        return cls.model_validate(params)


def unknown_keys(params: dict[str, Any], model: type[BaseModel], prefix: str = "") -> list[str]:
    """A sentence per key `model` does not have, with the nearest known one ("did you mean"),
    instead of pydantic's bare "Extra inputs are not permitted" (nested tables: `rewards.x`)."""
    known = list(model.model_fields)
    out = []
    for key, value in params.items():
        field = model.model_fields.get(key)
        if field is None:
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            out.append(f"unknown planner parameter {prefix + key!r}{hint} (known: {', '.join(known)})")
        elif isinstance(value, dict) and isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel):
            out.extend(unknown_keys(value, field.annotation, prefix=f"{prefix}{key}."))
    return out
