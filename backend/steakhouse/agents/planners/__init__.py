"""The hierarchical planners of the paper, as factories for agents/registry.py (which imports this
package; nothing here imports the registry, so the two form no import cycle).

- `fov_aware`: the paper's planner (V of Eq. 2: task costs and rewards; the KB enters through the
  modelled human's next subtask);
- `baseline`: the same planner with a fully perceiving model of the human;
- `fov_aware_kbcost`: an extension, not the paper's: `fov_aware` with `kb_gap_cost` = 2, which
  charges V(s') for every KB variable the modelled human has wrong (hierarchical.py says why and
  docs/results/ where its effect is measured). Any parameter can still be set, `kb_gap_cost` too.
"""

from __future__ import annotations

from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.agents.planners.hierarchical import HierarchicalPlanner, PlannerMemory

KBCOST_DEFAULT = 2.0  # fov_aware_kbcost's λ: one 10-step redundant trip's worth of time per wrong variable


def fov_aware(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    return HierarchicalPlanner(kitchen, PlannerConfig.from_params(params), fov_aware=True)


def baseline(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    return HierarchicalPlanner(kitchen, PlannerConfig.from_params(params), fov_aware=False)


def fov_aware_kbcost(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    cfg = PlannerConfig.from_params({"kb_gap_cost": KBCOST_DEFAULT, **params})
    return HierarchicalPlanner(kitchen, cfg, fov_aware=True, name="fov_aware_kbcost")


def validate(params: dict[str, Any]) -> None:
    """Raise ValueError (a pydantic ValidationError) for parameters the planners refuse."""
    PlannerConfig.from_params(params)


__all__ = [
    "KBCOST_DEFAULT",
    "HierarchicalPlanner",
    "PlannerConfig",
    "PlannerMemory",
    "baseline",
    "fov_aware",
    "fov_aware_kbcost",
    "validate",
]
