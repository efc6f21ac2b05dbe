"""The browser pages (built in frontend/ by the browser issue); a clear 404 page until then."""

from __future__ import annotations

from html import escape
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse, HTMLResponse, Response

from steakhouse.server.deps import SessionDep, StateDep
from steakhouse.store import studies as study_store

router = APIRouter(tags=["pages"], include_in_schema=False)


def _missing(title: str, message: str) -> HTMLResponse:
    body = (
        f"<!doctype html><html lang='en'><meta charset='utf-8'><title>{escape(title)}</title>"
        f"<body><h1>{escape(title)}</h1><p>{escape(message)}</p></body></html>"
    )
    return HTMLResponse(body, status_code=404)


def _page(frontend: Path, name: str) -> Response:
    path = frontend / name
    if not path.is_file():
        return _missing("Page not available", f"This server has no {name} (frontend/{name}).")
    return FileResponse(path, media_type="text/html")


@router.get("/study/{slug}")
def participant_page(slug: str, session: SessionDep, state: StateDep) -> Response:
    if study_store.get_study(session, slug=slug) is None:
        return _missing("Study not found", f"There is no study called {slug!r}.")
    return _page(state.settings.frontend_dir, "participant.html")


@router.get("/admin")
def admin_page(state: StateDep) -> Response:
    return _page(state.settings.frontend_dir, "admin.html")
