"""The admin API: every route needs the admin bearer token (401 otherwise)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException, Query, Response, status

from steakhouse.domain.layout import Layout, available_layouts, resolve_layout
from steakhouse.server.deps import SessionDep, StateDep, require_admin
from steakhouse.server.errors import problem, unprocessable
from steakhouse.server.schemas.admin import (
    CounterbalanceFill,
    EventPage,
    ExclusionCreate,
    LayoutAdmin,
    ParticipantAdmin,
    StudyDetail,
    StudyPut,
    StudyPutResult,
    StudySummary,
    TrialDetail,
)
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.services import admin_views
from steakhouse.store import participants as participant_store
from steakhouse.store import questionnaires as answer_store
from steakhouse.store import studies as study_store
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant, Study, Trial
from steakhouse.study.errors import StudyError

router = APIRouter(
    prefix="/api/admin", tags=["admin"], dependencies=[Depends(require_admin)], responses=error_responses(401)
)
# Lookups by id: 404 for an unknown one; 422 for a malformed path or query.
_LOOKUP = error_responses(404, 422)


def _study(session: SessionDep, slug: str) -> Study:
    study = study_store.get_study(session, slug=slug)
    if study is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {slug!r}")
    return study


def _participant(session: SessionDep, participant_id: str) -> Participant:
    participant = participant_store.get_participant(session, participant_id=participant_id)
    if participant is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no participant {participant_id!r}")
    return participant


def _trial(session: SessionDep, trial_id: str) -> Trial:
    trial = trial_store.get_trial(session, trial_id=trial_id)
    if trial is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no trial {trial_id!r}")
    return trial


@router.get("/studies", response_model=list[StudySummary])
def list_studies(session: SessionDep) -> list[StudySummary]:
    return admin_views.study_summaries(session)


@router.get("/studies/{slug}", response_model=StudyDetail, responses=_LOOKUP)
def read_study(slug: str, session: SessionDep) -> StudyDetail:
    return admin_views.study_detail(session, study=_study(session, slug))


@router.put(
    "/studies/{slug}",
    response_model=StudyPutResult,
    responses={201: {"description": "a new study was created"}, **error_responses(400, 413, 422)},
)
def put_study(slug: str, body: StudyPut, session: SessionDep, state: StateDep, response: Response) -> StudyPutResult:
    """Load or replace a study config. A changed config becomes a new version for new
    participants; those already enrolled keep theirs. 422 lists every problem. The body may be
    up to 1 MiB (STEAKHOUSE_UPLOAD_LIMIT_BYTES); larger is a 413."""
    try:
        result = admin_views.put_study(
            session,
            slug=slug,
            body=body,
            layout_names=state.layout_names,
            planner_names=state.planner_names,
        )
    except StudyError as exc:
        raise unprocessable(problem(["body"], str(p), "study_config") for p in exc.problems) from None
    if result.created:
        response.status_code = status.HTTP_201_CREATED
    return result


@router.get("/studies/{slug}/participants", response_model=list[ParticipantAdmin], responses=_LOOKUP)
def list_participants(slug: str, session: SessionDep) -> list[ParticipantAdmin]:
    return admin_views.participants_admin(session, study=_study(session, slug))


@router.get("/studies/{slug}/counterbalance", response_model=CounterbalanceFill, responses=_LOOKUP)
def read_counterbalance(slug: str, session: SessionDep) -> CounterbalanceFill:
    return admin_views.counterbalance(session, study=_study(session, slug))


@router.get("/participants/{participant_id}", response_model=ParticipantAdmin, responses=_LOOKUP)
def read_participant(participant_id: str, session: SessionDep) -> ParticipantAdmin:
    return admin_views.participant_admin(session, participant=_participant(session, participant_id))


@router.post(
    "/participants/{participant_id}/exclude",
    response_model=ParticipantAdmin,
    responses=error_responses(400, 404, 413, 422),
)
def exclude_participant(participant_id: str, body: ExclusionCreate, session: SessionDep) -> ParticipantAdmin:
    """Flag a participant as excluded, with the reason; their data stays, their slot frees."""
    return admin_views.exclude(session, participant=_participant(session, participant_id), reason=body.reason)


def _layout_of(state: StateDep, trial: Trial) -> Layout:
    return resolve_layout(trial.layout, state.settings.layouts_dir)


@router.get("/trials/{trial_id}", response_model=TrialDetail, responses=_LOOKUP)
def read_trial(trial_id: str, session: SessionDep, state: StateDep) -> TrialDetail:
    """A trial with its start (initial state, KB truth, station timings) as the engine builds it."""
    trial = _trial(session, trial_id)
    answers = answer_store.answers_for_trial(session, trial_id=trial.id)
    return admin_views.trial_detail(trial, answers, _layout_of(state, trial))


@router.get("/trials/{trial_id}/events", response_model=EventPage, responses=_LOOKUP)
def read_events(
    trial_id: str,
    session: SessionDep,
    state: StateDep,
    after_tick: int = Query(default=-1, description="only ticks after this one"),
    limit: int = Query(default=1000, ge=1, le=10_000),
) -> EventPage:
    """A trial's stored per-tick events, in tick order, a page at a time, each with the world's
    status of every KB variable after that tick (`truth`)."""
    trial = _trial(session, trial_id)
    return admin_views.events_page(
        session, trial=trial, layout=_layout_of(state, trial), after_tick=after_tick, limit=limit
    )


@router.get("/layouts/{name}", response_model=LayoutAdmin, responses=_LOOKUP)
def read_layout(name: str, state: StateDep) -> LayoutAdmin:
    """A layout's grid and timings, for drawing a trial's full kitchen in the replay (admin only:
    participants only ever see the FOV-masked frames). Only names from layouts/, never paths."""
    if name not in state.layout_names:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no layout {name!r}")
    return LayoutAdmin(**available_layouts(state.settings.layouts_dir)[name].to_dict())
