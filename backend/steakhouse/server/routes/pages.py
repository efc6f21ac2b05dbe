"""The browser pages (built in frontend/ by the browser issue); a clear 404 page until then."""

from __future__ import annotations

from html import escape
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse, HTMLResponse, Response

from steakhouse.server.deps import SessionDep, StateDep
from steakhouse.store import studies as study_store

router = APIRouter(tags=["pages"], include_in_schema=False)


def _missing(title: str, message: str, *, way_on: str = "") -> HTMLResponse:
    """A 404 page in the app's own look (its stylesheet; no inline script or style, for the CSP),
    saying what is wrong and what to do next."""
    body = (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{escape(title)}</title><link rel='stylesheet' href='/static/css/app.css'></head>"
        "<body class='participant'><header class='topbar'><span class='brand'>Steakhouse study</span></header>"
        f"<main><section class='card' role='alert' data-testid='not-found'><h1>{escape(title)}</h1>"
        f"<p>{escape(message)}</p>{way_on}</section></main></body></html>"
    )
    return HTMLResponse(body, status_code=404)


# What a participant on a wrong or closed study link can do (they have no other page to go to).
STUDY_WAY_ON = (
    "<p>Please check the address: it should be exactly the link from the recruitment page "
    "(for example Prolific). If you used that link, the study may have been closed: return to the "
    "recruitment page and message the researchers.</p>"
    "<div class='actions'><a class='button primary' href='' data-testid='not-found-retry'>Try the link again</a></div>"
)


def _page(frontend: Path, name: str) -> Response:
    path = frontend / name
    if not path.is_file():
        return _missing("Page not available", f"This server has no {name} (frontend/{name}).")
    return FileResponse(path, media_type="text/html")


@router.get("/study/{slug}")
def participant_page(slug: str, session: SessionDep, state: StateDep) -> Response:
    if study_store.get_study(session, slug=slug) is None:
        return _missing("Study not found", f"There is no study called {slug!r} on this server.", way_on=STUDY_WAY_ON)
    return _page(state.settings.frontend_dir, "participant.html")


@router.get("/admin")
def admin_page(state: StateDep) -> Response:
    return _page(state.settings.frontend_dir, "admin.html")
