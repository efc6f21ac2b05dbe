"""Admin downloads of a study's exports, and its analysis for the dashboard.

    GET /api/admin/studies/{slug}/export/{trials|events|questionnaires|participants}.csv
    GET /api/admin/studies/{slug}/export/codebook.md
    GET /api/admin/studies/{slug}/analysis[?dv=…&dv=…&within=A&within=B&drop_incomplete=…]
    GET /api/admin/studies/{slug}/analysis/report.html   (self-contained: plots inlined)
    GET /api/admin/studies/{slug}/analysis/{dv}.png

CSV downloads stream: rows are read and sent in chunks from a session of their own, so a
study with millions of events downloads in bounded memory.
"""

from __future__ import annotations

import base64
from collections.abc import Iterator
from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, Query, Response, status
from fastapi.responses import StreamingResponse
from pydantic import BaseModel

from steakhouse.analysis import AnalysisInputError, DvAnalysis
from steakhouse.analysis.plot import interaction_png
from steakhouse.analysis.report import document, render_html
from steakhouse.server.deps import SessionDep, StateDep, require_admin
from steakhouse.server.errors import problem, unprocessable
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.services.analysis import (
    DEFAULT_DVS,
    StudyAnalysis,
    default_between,
    default_within,
    study_analysis,
)
from steakhouse.server.services.catalog import config_of
from steakhouse.server.services.exports import export_context
from steakhouse.server.state import AppState
from steakhouse.store import studies as study_store
from steakhouse.store.codebook import codebook_markdown
from steakhouse.store.export import TABLES
from steakhouse.store.models import Study

router = APIRouter(
    prefix="/api/admin",
    tags=["exports"],
    dependencies=[Depends(require_admin)],
    responses=error_responses(401, 404, 422),
)

# Exports hold personal data (recruitment ids): never keep them in a browser or proxy cache.
NO_STORE = {"Cache-Control": "no-store"}


class StudyAnalysisPublic(BaseModel):
    study: str
    trials_used: int
    notes: list[str]
    results: dict[str, DvAnalysis]


def _study(session: SessionDep, slug: str) -> Study:
    study = study_store.get_study(session, slug=slug)
    if study is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {slug!r}")
    return study


def _stream(state: AppState, slug: str, table: str) -> Iterator[str]:
    # Its own session: the request's session is closed by the time the body streams.
    with state.db.session() as session:
        study = study_store.get_study(session, slug=slug)
        if study is None:  # deleted between the check and the first chunk
            return
        yield from TABLES[table].chunks(session, export_context(session, study))


@router.get("/studies/{slug}/export/codebook.md", response_class=Response)
def download_codebook(slug: str, session: SessionDep) -> Response:
    context = export_context(session, _study(session, slug))
    return Response(
        codebook_markdown(context),
        media_type="text/markdown; charset=utf-8",
        headers={**NO_STORE, "Content-Disposition": f'attachment; filename="{slug}-codebook.md"'},
    )


@router.get("/studies/{slug}/export/{table}.csv", response_class=StreamingResponse)
def download_table(slug: str, table: str, session: SessionDep, state: StateDep) -> StreamingResponse:
    if table not in TABLES:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no export {table!r} (one of {', '.join(TABLES)})")
    _study(session, slug)
    return StreamingResponse(
        _stream(state, slug, table),
        media_type="text/csv; charset=utf-8",
        headers={**NO_STORE, "Content-Disposition": f'attachment; filename="{slug}-{table}.csv"'},
    )


DvQuery = Annotated[list[str] | None, Query(description="DV column of trials.csv (repeatable)")]
WithinQuery = Annotated[list[str] | None, Query(description="within factor (repeatable, in order)")]
BetweenQuery = Annotated[
    list[str] | None,
    Query(description="between-subject factor (repeatable; default: the study's `[between]` view, if any)"),
]


def _analyse(
    session: SessionDep,
    slug: str,
    dv: list[str] | None,
    within: list[str] | None,
    drop_incomplete: bool,
    include_excluded: bool,
    between: list[str] | None = None,
) -> StudyAnalysis:
    study = _study(session, slug)
    version = study_store.current_version(session, study_id=study.id)
    config = config_of(version) if version else None
    factors = list(within or default_within(config))
    try:
        return study_analysis(
            session,
            study,
            dvs=list(dict.fromkeys(dv or DEFAULT_DVS)),
            within=factors,
            between=list(between) if between is not None else default_between(config, factors),
            drop_incomplete=drop_incomplete,
            include_excluded=include_excluded,
        )
    except (AnalysisInputError, ValueError) as exc:
        raise unprocessable([problem(["query"], str(exc), "analysis_input")]) from None


@router.get("/studies/{slug}/analysis", response_model=StudyAnalysisPublic)
def read_analysis(
    slug: str,
    session: SessionDep,
    dv: DvQuery = None,
    within: WithinQuery = None,
    between: BetweenQuery = None,
    drop_incomplete: bool = True,
    include_excluded: bool = False,
) -> StudyAnalysisPublic:
    """The repeated-measures ANOVA of the study's finished main trials (default: KB gap and
    interruptions by planner × layout; a study with a between-subject view gets the mixed-design
    ANOVA with `view` between subjects). A live study has unfinished participants, so they are
    dropped (and listed) unless `drop_incomplete=false`; 422 says why when nothing can be run."""
    result = _analyse(session, slug, dv, within, drop_incomplete, include_excluded, between)
    return StudyAnalysisPublic(
        study=slug,
        trials_used=result.trials_used,
        notes=result.notes,
        results=result.analysis.results,
    )


@router.get("/studies/{slug}/analysis/report.html", response_class=Response)
def read_analysis_report(
    slug: str,
    session: SessionDep,
    dv: DvQuery = None,
    within: WithinQuery = None,
    between: BetweenQuery = None,
    drop_incomplete: bool = True,
    include_excluded: bool = False,
) -> Response:
    result = _analyse(session, slug, dv, within, drop_incomplete, include_excluded, between)
    analysis = result.analysis
    images = {
        name: "data:image/png;base64," + base64.b64encode(interaction_png(cells)).decode()
        for name, cells in analysis.cells.items()
    }
    blocks = document(analysis, f"study {slug} (live database)", images)
    return Response(
        render_html(blocks, f"ANOVA report: {slug}"),
        media_type="text/html; charset=utf-8",
        headers=NO_STORE,
    )


@router.get("/studies/{slug}/analysis/{dv}.png", response_class=Response)
def read_analysis_plot(
    slug: str,
    dv: str,
    session: SessionDep,
    within: WithinQuery = None,
    between: BetweenQuery = None,
    drop_incomplete: bool = True,
    include_excluded: bool = False,
) -> Response:
    result = _analyse(session, slug, [dv], within, drop_incomplete, include_excluded, between)
    png = interaction_png(result.analysis.cells[dv])
    return Response(png, media_type="image/png", headers=NO_STORE)
