"""What the app prepares before serving: migrated database, loaded studies, the admin token.

`prepare` is run by `steakhouse serve` before uvicorn starts (so a bad study file is a clean
error message and exit 1, not a traceback) and by the app's lifespan when none was given.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from steakhouse.agents.registry import planner_names
from steakhouse.domain.layout import available_layouts
from steakhouse.server.game.sim_clock import SimulatedClock
from steakhouse.server.services.auth import ensure_admin_token
from steakhouse.server.services.catalog import sync_study_files
from steakhouse.server.settings import Settings
from steakhouse.store.db import Database
from steakhouse.store.migrate import upgrade
from steakhouse.study.check import load_study_dir

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class AppState:
    settings: Settings
    db: Database
    admin_token_hash: str
    layout_names: frozenset[str]
    planner_names: tuple[str, ...]
    # A pilot's in-process server only (bots/pilot.py sets it; no setting can): server/game/sim_clock.py.
    sim_clock: SimulatedClock | None = None


def prepare(settings: Settings) -> AppState:
    """Raises StudyError / LayoutError for bad configs (every problem listed)."""
    url = settings.resolved_database_url
    upgrade(url, migrations_dir=settings.migrations_dir)
    layouts = frozenset(available_layouts(settings.layouts_dir))
    planners = planner_names()
    studies = (
        load_study_dir(settings.studies_dir, layout_names=layouts, planner_names=planners)
        if settings.studies_dir.is_dir()
        else []
    )
    db = Database(url)
    try:
        with db.session() as session:
            sync_study_files(session, studies=studies)
            env_token = settings.admin_token.get_secret_value() if settings.admin_token else None
            token_hash = ensure_admin_token(session, env_token=env_token)
    except BaseException:
        db.dispose()
        raise
    log.info(
        "database %s; %d studies; %d layouts; planners: %s",
        db.engine.url.render_as_string(hide_password=True),
        len(studies),
        len(layouts),
        ", ".join(planners),
    )
    return AppState(
        settings=settings,
        db=db,
        admin_token_hash=token_hash,
        layout_names=layouts,
        planner_names=planners,
    )
