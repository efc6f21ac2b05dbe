"""The hierarchical planners of the paper; importing this registers them."""

from __future__ import annotations

from typing import Any

from steakhouse.agents import registry
from steakhouse.agents.context import Kitchen
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.agents.planners.hierarchical import HierarchicalPlanner, PlannerMemory


def fov_aware(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    return HierarchicalPlanner(kitchen, PlannerConfig.from_params(params), fov_aware=True)


def baseline(kitchen: Kitchen, params: dict[str, Any]) -> HierarchicalPlanner:
    return HierarchicalPlanner(kitchen, PlannerConfig.from_params(params), fov_aware=False)


def _validate(params: dict[str, Any]) -> None:
    PlannerConfig.from_params(params)


registry.register("fov_aware", fov_aware, _validate)
registry.register("baseline", baseline, _validate)

__all__ = ["HierarchicalPlanner", "PlannerConfig", "PlannerMemory", "baseline", "fov_aware"]
