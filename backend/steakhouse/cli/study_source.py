"""A study config by slug, from the study folder `steakhouse serve` loads (for pilot and power)."""

from __future__ import annotations

from pathlib import Path

from steakhouse.agents.registry import planner_names
from steakhouse.domain.layout import available_layouts
from steakhouse.study.check import load_study_dir
from steakhouse.study.config import StudyConfig
from steakhouse.study.errors import StudyError


def find_study(slug: str, studies_dir: Path | None = None) -> StudyConfig:
    """The checked config of study `slug` (default folder: the server's, STEAKHOUSE_STUDIES_DIR
    or the repo's studies/). Raises StudyError naming the known slugs when there is none."""
    from steakhouse.server.settings import Settings

    settings = Settings()
    directory = studies_dir or settings.studies_dir
    if not directory.is_dir():
        raise StudyError([f"{directory}: no such study folder"])
    layout_names = available_layouts(settings.layouts_dir)
    studies = load_study_dir(directory, layout_names=layout_names, planner_names=planner_names())
    for checked in studies:
        if checked.config.slug == slug:
            return checked.config
    known = ", ".join(sorted(c.config.slug for c in studies)) or "none"
    raise StudyError([f"no study {slug!r} in {directory} (studies: {known})"])
