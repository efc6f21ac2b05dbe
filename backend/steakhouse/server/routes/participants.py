"""The participant flow: entry (or resume), consent, progress.

Every call after entry carries the participant's bearer token, and a token only ever reaches
its own participant: another id in the path is a 403. Responses never name a trial's planner.
"""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException, status

from steakhouse.server.deps import CurrentParticipant, SessionDep, StateDep, limit_entries
from steakhouse.server.errors import problem, unprocessable
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.schemas.participant import (
    EntryCreate,
    EntryPublic,
    NextStep,
    ProgressPublic,
    StudyTexts,
    TrialPublic,
    TrialStatusPublic,
)
from steakhouse.server.services import flow
from steakhouse.server.services.enrollment import Enrollment, MissingIdentity, ScreenedOut, StudyNotFound, enroll
from steakhouse.store.models import Participant

router = APIRouter(tags=["participants"])


@router.post(
    "/api/studies/{slug}/participants",
    response_model=EntryPublic,
    status_code=status.HTTP_201_CREATED,
    responses=error_responses(400, 404, 409, 413, 422, 429),
    dependencies=[Depends(limit_entries)],
)
def enter_study(slug: str, body: EntryCreate, session: SessionDep, state: StateDep) -> EntryPublic:
    """Enter a study, or resume: the same recruitment id returns the same participant and
    assignment (with a fresh token; the few latest earlier tokens stay valid, older ones are
    dropped). Always 201, `resumed` tells. Entries are rate-limited per client address (429)."""
    try:
        entry = enroll(
            session,
            slug=slug,
            external_ids=body.external_ids,
            planner_names=state.planner_names,
            trial_seed=state.sim_clock.trial_seed if state.sim_clock else None,
        )
    except StudyNotFound:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {slug!r}") from None
    except MissingIdentity as exc:  # the schema requires one already; enroll checks again
        raise unprocessable([problem(["body", "external_ids"], str(exc), "missing_identity")]) from None
    except ScreenedOut as exc:
        raise HTTPException(
            status.HTTP_409_CONFLICT,
            detail=f"this participant did not pass the browser check ({exc}); run the check again",
        ) from None
    return entry_public(entry)


def entry_public(entry: Enrollment) -> EntryPublic:
    participant = entry.participant
    return EntryPublic(
        participant_id=participant.id,
        token=entry.token,
        resumed=entry.resumed,
        trials=[
            TrialPublic(trial_id=t.id, position=t.position, practice=t.practice, layout=t.layout, view=t.view)
            for t in participant.trials
        ],
    )


def _own(participant_id: str, participant: Participant) -> Participant:
    if participant.id != participant_id:
        raise HTTPException(status.HTTP_403_FORBIDDEN, detail="this token belongs to another participant")
    return participant


def progress_public(progress: flow.Progress) -> ProgressPublic:
    participant, config = progress.participant, progress.config
    complete = progress.step == "complete"
    return ProgressPublic(
        participant_id=participant.id,
        study=StudyTexts(
            slug=config.slug,
            title=config.title,
            consent=config.consent,
            instructions=config.instructions,
        ),
        status=participant.status,
        consented=participant.consented_at is not None,
        next=NextStep(step=progress.step, trial_id=progress.trial_id),
        trials_done=progress.finished_trials,
        trials_total=len(progress.trials),
        trials=[
            TrialStatusPublic(
                trial_id=row.trial.id,
                position=row.trial.position,
                practice=row.trial.practice,
                layout=row.trial.layout,
                view=row.trial.view,
                status=row.trial.status,
                questionnaire=row.questionnaire,
            )
            for row in progress.trials
        ],
        completion_code=config.completion.code if complete else None,
        redirect_url=str(config.completion.redirect_url) if complete and config.completion.redirect_url else None,
    )


@router.get(
    "/api/participants/{participant_id}", response_model=ProgressPublic, responses=error_responses(401, 403, 422)
)
def read_progress(participant_id: str, participant: CurrentParticipant, session: SessionDep) -> ProgressPublic:
    """Progress and the next step; `completion_code` (and `redirect_url`) once finished."""
    return progress_public(flow.progress(session, participant=_own(participant_id, participant)))


@router.post(
    "/api/participants/{participant_id}/consent",
    response_model=ProgressPublic,
    responses=error_responses(401, 403, 422),
)
def give_consent(participant_id: str, participant: CurrentParticipant, session: SessionDep) -> ProgressPublic:
    """Record consent (idempotent: the first time is kept)."""
    return progress_public(flow.consent(session, participant=_own(participant_id, participant)))
