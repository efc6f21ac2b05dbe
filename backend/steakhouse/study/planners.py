"""Resolve a study's planner names against the engine's planner registry.

A name the engine has is used as is. A name DESIGN.md promises (`fov_aware`, `baseline`) but the
engine does not have yet is mapped to `greedy`, loudly: a warning in the log, and the effective
planner recorded on every trial (trials.planner_effective) so the export shows it. Any other
unknown name is a config error, so a typo never silently becomes another planner.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

# Planner names DESIGN.md defines as contract, whether or not this checkout's engine has them.
CONTRACT_PLANNERS: tuple[str, ...] = ("fov_aware", "baseline")
FALLBACK_PLANNER = "greedy"


@dataclass(frozen=True, slots=True)
class PlannerResolution:
    requested: str
    effective: str

    @property
    def substituted(self) -> bool:
        return self.requested != self.effective

    @property
    def warning(self) -> str | None:
        if not self.substituted:
            return None
        return (
            f"planner {self.requested!r} is not in this engine yet; "
            f"trials use {self.effective!r} instead (recorded as planner_effective)"
        )


def resolve_planner(name: str, available: Iterable[str]) -> PlannerResolution:
    """Raises ValueError for a name that is neither available nor a contract name."""
    names = tuple(available)
    if name in names:
        return PlannerResolution(name, name)
    if name in CONTRACT_PLANNERS and FALLBACK_PLANNER in names:
        return PlannerResolution(name, FALLBACK_PLANNER)
    raise ValueError(f"unknown planner {name!r} (the engine has: {', '.join(names) or 'none'})")


def engine_planner_names() -> tuple[str, ...]:
    from steakhouse.agents.registry import planner_names

    return tuple(planner_names())
