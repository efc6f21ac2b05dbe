"""The hierarchical planners of the paper, as factories for agents/registry.py (which imports this
package; nothing here imports the registry, so the two form no import cycle)."""

from __future__ import annotations

from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.agents.planners.hierarchical import HierarchicalPlanner, PlannerMemory


def fov_aware(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    return HierarchicalPlanner(kitchen, PlannerConfig.from_params(params), fov_aware=True)


def baseline(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    return HierarchicalPlanner(kitchen, PlannerConfig.from_params(params), fov_aware=False)


def validate(params: dict[str, Any]) -> None:
    """Raise ValueError (a pydantic ValidationError) for parameters the planners refuse."""
    PlannerConfig.from_params(params)


__all__ = ["HierarchicalPlanner", "PlannerConfig", "PlannerMemory", "baseline", "fov_aware", "validate"]
