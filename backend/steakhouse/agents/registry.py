"""Robot policies by contract name. Parameters come from the study config or the CLI as a dict."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from steakhouse.agents import planners
from steakhouse.agents.base import RobotPolicy
from steakhouse.agents.context import Kitchen
from steakhouse.agents.greedy import GreedyRobot

Factory = Callable[[Kitchen, dict[str, Any]], RobotPolicy]


def _no_params(params: dict[str, Any]) -> None:
    if params:
        raise ValueError(f"planner 'greedy' takes no parameters, got {sorted(params)}")


def _greedy(kitchen: Kitchen, params: dict[str, Any]) -> RobotPolicy:
    _no_params(params)
    return GreedyRobot(kitchen)


_FACTORIES: dict[str, Factory] = {
    "greedy": _greedy,
    "fov_aware": planners.fov_aware,
    "baseline": planners.baseline,
    "fov_aware_kbcost": planners.fov_aware_kbcost,  # an extension: fov_aware with kb_gap_cost = 2
}
_VALIDATORS: dict[str, Callable[[dict[str, Any]], None]] = {
    "greedy": _no_params,
    "fov_aware": planners.validate,
    "baseline": planners.validate,
    "fov_aware_kbcost": planners.validate,
}


def register(name: str, factory: Factory, validate: Callable[[dict[str, Any]], None] | None = None) -> None:
    """`validate(params)` raises ValueError for parameters the planner would refuse, so a study
    config can be checked without building a kitchen."""
    _FACTORIES[name] = factory
    if validate is not None:
        _VALIDATORS[name] = validate


def check_params(name: str, params: dict[str, Any]) -> None:
    """Raise ValueError (pydantic's ValidationError is one) if `name` would refuse `params`."""
    if name not in _FACTORIES:
        raise KeyError(f"unknown planner {name!r}; known: {', '.join(_FACTORIES)}")
    validator = _VALIDATORS.get(name)
    if validator is not None:
        validator(dict(params))


def planner_names() -> tuple[str, ...]:
    return tuple(_FACTORIES)


def make_policy(name: str, kitchen: Kitchen, params: dict[str, Any] | None = None) -> RobotPolicy:
    if name not in _FACTORIES:
        raise KeyError(f"unknown planner {name!r}; known: {', '.join(_FACTORIES)}")
    return _FACTORIES[name](kitchen, dict(params or {}))
