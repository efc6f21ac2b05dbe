"""Assembles the FastAPI app; the parts live in routes/, services/, schemas/ and deps.py."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from steakhouse.server.errors import install_error_handlers
from steakhouse.server.game.manager import TrialManager
from steakhouse.server.limits import BodyLimitMiddleware, route_limits
from steakhouse.server.log_filters import install_log_filters
from steakhouse.server.ratelimit import RateLimiter
from steakhouse.server.routes import (
    admin,
    exports,
    health,
    pages,
    participants,
    pilots,
    screening,
    studies,
    trials,
    ws,
)
from steakhouse.server.security_headers import SecurityHeadersMiddleware
from steakhouse.server.services.pilots import PilotRunner
from steakhouse.server.settings import Settings, get_settings
from steakhouse.server.state import AppState, prepare
from steakhouse.server.unavailable import install_database_unavailable
from steakhouse.server.url_guard import UrlGuardMiddleware


def create_app(settings: Settings | None = None, *, state: AppState | None = None) -> FastAPI:
    """The app; `state` is what `prepare` made (else the lifespan prepares it at startup)."""
    settings = settings or (state.settings if state else get_settings())

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        app.state.steakhouse = state or prepare(settings)
        # The live trials (tick loops, planner workers); it pauses running trials on shutdown.
        app.state.trials = TrialManager(app.state.steakhouse)
        await app.state.trials.start()
        # Simulated pilots started from the dashboard (child processes; stopped with the app).
        app.state.pilots = PilotRunner(app.state.steakhouse.settings)
        try:
            yield
        finally:
            await app.state.pilots.stop()
            await app.state.trials.stop()
            app.state.steakhouse.db.dispose()

    app = FastAPI(
        title="Steakhouse",
        summary="User studies of human-robot collaboration under a limited field of view",
        lifespan=lifespan,
    )
    install_database_unavailable(app)
    for module in (health, studies, participants, screening, trials, admin, exports, pilots, pages, ws):
        app.include_router(module.router)
    install_error_handlers(app)
    install_log_filters()
    default_limit, limits = route_limits(body_limit=settings.body_limit_bytes, upload_limit=settings.upload_limit_bytes)
    app.add_middleware(BodyLimitMiddleware, default_limit=default_limit, routes=limits)
    app.add_middleware(UrlGuardMiddleware)
    # Outermost: every answer gets the headers, the guards' 413 and 422 too.
    app.add_middleware(SecurityHeadersMiddleware)
    app.state.entry_limiter = (
        RateLimiter(rate=settings.entry_rate_per_s, burst=settings.entry_burst)
        if settings.entry_rate_per_s > 0
        else None
    )
    if settings.frontend_dir.is_dir():
        app.mount("/static", StaticFiles(directory=settings.frontend_dir), name="static")
    return app
