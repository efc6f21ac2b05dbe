"""A participant's own trials: what the game page needs, and the questionnaire after each."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Response, status

from steakhouse.server.deps import CurrentParticipant, SessionDep, StateDep
from steakhouse.server.errors import problem, unprocessable
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.schemas.participant import (
    AnswersCreate,
    AnswersPublic,
    NextStep,
    QuestionnaireItemPublic,
    TrialDetailPublic,
)
from steakhouse.server.services import flow
from steakhouse.server.services.catalog import config_of
from steakhouse.server.services.trial_params import runtime_for
from steakhouse.store import questionnaires as answer_store
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant, Trial

router = APIRouter(prefix="/api/trials", tags=["trials"])


def _own_trial(session: SessionDep, trial_id: str, participant: Participant) -> Trial:
    trial = trial_store.get_trial_for_participant(session, trial_id=trial_id, participant_id=participant.id)
    if trial is None:  # absent or someone else's: the same answer, so ids leak nothing
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail="no such trial for this participant")
    return trial


@router.get("/{trial_id}", response_model=TrialDetailPublic, responses=error_responses(401, 404, 422))
def read_trial(
    trial_id: str, participant: CurrentParticipant, session: SessionDep, state: StateDep
) -> TrialDetailPublic:
    trial = _own_trial(session, trial_id, participant)
    runtime = runtime_for(trial, tick_hz_override=state.settings.tick_hz)
    config = config_of(participant.study_version)
    items = flow.items_for(config, trial)
    answered = answer_store.trial_answered(session, trial_id=trial.id)
    return TrialDetailPublic(
        trial_id=trial.id,
        position=trial.position,
        practice=trial.practice,
        layout=trial.layout,
        view=trial.view,
        status=trial.status,
        questionnaire="none" if not items else ("done" if answered else "pending"),
        tick_hz=runtime.tick_hz,
        fov_degrees=runtime.fov_degrees,
        remember_seen=config.remember_seen,
        horizon=runtime.horizon,
        time_limit_s=runtime.time_limit_s,
        questionnaire_items=[QuestionnaireItemPublic(**item.model_dump()) for item in items],
        ready_timeout_s=runtime.ready_timeout_s,
        round_summary=config.round_summary,
    )


@router.post(
    "/{trial_id}/questionnaire",
    response_model=AnswersPublic,
    status_code=status.HTTP_201_CREATED,
    responses={
        200: {"description": "the same answers were already stored"},
        **error_responses(400, 401, 404, 409, 413, 422),
    },
)
def submit_questionnaire(
    trial_id: str,
    body: AnswersCreate,
    participant: CurrentParticipant,
    session: SessionDep,
    response: Response,
) -> AnswersPublic:
    """Answers for a finished trial: 201 stored; 200 the same answers again; 409 different
    answers already stored, or the trial is not finished; 422 invalid (problems per item)."""
    trial = _own_trial(session, trial_id, participant)
    try:
        saved = flow.submit_answers(session, participant=participant, trial=trial, answers=body.answers)
    except flow.QuestionnaireRejected as exc:
        if exc.problems:
            problems = [
                problem(["body", "answers", item], msg, "questionnaire_answer") for item, msg in exc.problems.items()
            ]
            raise unprocessable(problems) from None
        raise HTTPException(exc.status, detail=exc.detail) from None
    if not saved.created:
        response.status_code = status.HTTP_200_OK
    progress = flow.progress(session, participant=participant)
    return AnswersPublic(
        trial_id=trial.id,
        answers=saved.answers,
        created=saved.created,
        next=NextStep(step=progress.step, trial_id=progress.trial_id),
    )
