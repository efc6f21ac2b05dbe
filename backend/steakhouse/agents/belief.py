"""Belief over the human's current subtask, updated each tick from what the robot observes.

A subtask gains belief when the human's heading aligns with its station and the distance to it
shrinks, and only if it is feasible given the modelled KB and what the human holds; infeasible
subtasks get (near) zero. As in the original: a feasibility prior mixed with motion evidence
(weights belief_prior_mix / 1 - belief_prior_mix), a floor for feasible subtasks, and a reset to
the prior when the human's hands change (a new subtask starts then).
"""

from __future__ import annotations

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.domain import subtasks
from steakhouse.domain.state import HUMAN, AgentState, WorldState

NAMES = subtasks.SUBTASK_NAMES
INFEASIBLE = 1e-6


def feasible(kitchen: Kitchen, kb_values: tuple[str, ...], holding: str | None) -> np.ndarray:
    """Which subtasks the human could sensibly be doing, per its (modelled) KB."""
    status: dict[str, list[str]] = {"grill": [], "board": [], "sink": []}
    for var, value in zip(kitchen.knowledge.vars, kb_values, strict=True):
        if var.kind in status:
            status[var.kind].append(value)
    ok = np.zeros(len(NAMES), dtype=bool)
    for i, name in enumerate(NAMES):
        if not subtasks.can_start(name, holding):
            continue
        if name == "pickup_meat":
            ok[i] = "empty" in status["grill"]
        elif name == "pickup_onion":
            ok[i] = "empty" in status["board"]
        elif name == "chop_onion":
            ok[i] = any(v.startswith("onion") for v in status["board"])
        elif name == "wash_plate":
            ok[i] = any(v.startswith("dirty") for v in status["sink"])
        elif name == "pickup_clean_plate":
            ok[i] = "clean" in status["sink"]
        elif name == "place_on_counter":
            # Setting something down is what the human model does only when the carried object's
            # station is known to be taken (or, with a clean plate, no steak is on the grill).
            ok[i] = _station_taken(holding, status)
        else:
            ok[i] = True  # pickup_plate (the fallback) and every carry subtask
    return ok


_LOADS = {"meat": "grill", "onion": "board", "plate": "sink"}


def _station_taken(holding: str | None, status: dict[str, list[str]]) -> bool:
    if holding in _LOADS:
        return "empty" not in status[_LOADS[holding]]
    if holding == "clean_plate":
        return all(v == "empty" for v in status["grill"])
    return False


def prior(ok: np.ndarray, floor: float) -> np.ndarray:
    p = np.where(ok, 1.0, INFEASIBLE)
    p = p / p.sum()
    return _floor(p, ok, floor)


def _floor(p: np.ndarray, ok: np.ndarray, floor: float) -> np.ndarray:
    p = np.where(ok, np.maximum(p, floor), INFEASIBLE)
    return p / p.sum()


def motion_evidence(kitchen: Kitchen, state: WorldState, before: AgentState, after: AgentState) -> np.ndarray:
    """Likelihood of the human's last move under each subtask: progress and heading."""
    ev = np.empty(len(NAMES))
    for i, name in enumerate(NAMES):
        target = subtasks.target(kitchen.layout, kitchen.paths, state, after, name)
        if target is None:
            ev[i] = 0.1
            continue
        d0 = kitchen.paths.distance(before, target)
        d1 = kitchen.paths.distance(after, target)
        progress = 0.8 if d1 < d0 else 0.5 if d1 == d0 else 0.15
        tx, ty = target[0] - after.pos[0], target[1] - after.pos[1]
        heading = 1.0 if tx * after.facing[0] + ty * after.facing[1] > 0 else 0.6
        ev[i] = progress * heading
    return ev / ev.sum()


def update(
    kitchen: Kitchen,
    belief: np.ndarray,
    kb_values: tuple[str, ...],
    before: AgentState,
    state: WorldState,
    *,
    prior_mix: float,
    floor: float,
) -> np.ndarray:
    """b'(s) ∝ feasible(s) · [mix · b(s) + (1 - mix) · evidence(s)] · evidence(s), floored."""
    after = state.agents[HUMAN]
    ok = feasible(kitchen, kb_values, after.holding)
    if before.holding != after.holding:
        return prior(ok, floor)
    ev = motion_evidence(kitchen, state, before, after)
    p = (prior_mix * belief + (1 - prior_mix) * ev) * ev
    p = np.where(ok, p, 0.0)
    if p.sum() <= 0:
        return prior(ok, floor)
    return _floor(p / p.sum(), ok, floor)
