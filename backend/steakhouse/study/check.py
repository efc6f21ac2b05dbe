"""Checks a study config against the engine: its layouts exist and its planners resolve.

`StudyConfig` validation alone knows nothing of `layouts/` or the planner registry; this module
joins them, for `steakhouse study check` and for the server's startup.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable
from dataclasses import dataclass
from pathlib import Path

from steakhouse.agents.registry import check_params
from steakhouse.study.config import StudyConfig, load_study
from steakhouse.study.errors import StudyError


@dataclass(frozen=True, slots=True)
class CheckedStudy:
    config: StudyConfig
    source: str
    # Settings that validate but do nothing in this study (said at check and at startup).
    advice: tuple[str, ...] = ()

    @property
    def warnings(self) -> list[str]:
        return [f"{self.source}: {text}" for text in self.advice]


def check_study(
    config: StudyConfig,
    *,
    source: str,
    layout_names: Collection[str],
    planner_names: Iterable[str],
) -> CheckedStudy:
    """Raises StudyError listing every layout or planner the engine lacks."""
    available = tuple(planner_names)
    problems: list[str] = []
    wanted_layouts = [(f"factors.layout[{i}]", name) for i, name in enumerate(config.factors.layout)]
    wanted_planners = [(f"factors.planner[{i}]", name) for i, name in enumerate(config.factors.planner)]
    if config.practice:
        wanted_layouts.append(("practice.layout", config.practice.layout))
        wanted_planners.append(("practice.planner", config.practice.planner))
    for loc, name in wanted_layouts:
        if name not in layout_names:
            known = ", ".join(sorted(layout_names)) or "none"
            problems.append(f"{source}: {loc}: unknown layout {name!r} (layouts: {known})")
    known_planners: list[str] = []
    for loc, name in wanted_planners:
        if name in available:
            known_planners.append(name)
        else:
            known = ", ".join(available) or "none"
            problems.append(f"{source}: {loc}: unknown planner {name!r} (the engine has: {known})")
    for name in dict.fromkeys(known_planners):
        try:
            check_params(name, config.planner_params(name))
        except (KeyError, ValueError) as exc:
            problems.append(f"{source}: planners.{name}: {_describe(exc)}")
    if problems:
        raise StudyError(problems)
    return CheckedStudy(config=config, source=source, advice=_advice(config))


def _advice(config: StudyConfig) -> tuple[str, ...]:
    views = {config.view_of(c) for c in config.conditions}
    views |= set(config.between.view) if config.between else set()
    views |= {config.practice.view} if config.practice and config.practice.view else set()
    if config.remember_seen and "first_person" not in views:
        return ("remember_seen: no trial of this study is first person, so it has no effect",)
    return ()


def _describe(exc: Exception) -> str:
    """A pydantic error as 'field: message; …', anything else as its text."""
    errors = getattr(exc, "errors", None)
    if callable(errors):
        return "; ".join(".".join(str(p) for p in e["loc"]) + ": " + e["msg"] for e in errors())
    return str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)


def load_checked(path: Path, *, layout_names: Collection[str], planner_names: Iterable[str]) -> CheckedStudy:
    config = load_study(path)
    return check_study(config, source=str(path), layout_names=layout_names, planner_names=planner_names)


def load_study_dir(
    directory: Path, *, layout_names: Collection[str], planner_names: Iterable[str]
) -> list[CheckedStudy]:
    """Every `*.toml` in `directory`, checked; one StudyError with all files' problems."""
    names = tuple(planner_names)
    studies: list[CheckedStudy] = []
    problems: list[str] = []
    seen: dict[str, str] = {}
    for path in sorted(directory.glob("*.toml")):
        try:
            checked = load_checked(path, layout_names=layout_names, planner_names=names)
        except StudyError as exc:
            problems.extend(exc.problems)
            continue
        slug = checked.config.slug
        if slug in seen:
            problems.append(f"{path}: slug: {slug!r} is already used by {seen[slug]}")
            continue
        seen[slug] = str(path)
        studies.append(checked)
    if problems:
        raise StudyError(problems)
    return studies
