"""The participant's path: consent, practice, trials in order, a questionnaire after each trial,
then the completion code. `progress` works out the next step from the stored rows alone, so a
reload or a reconnect always lands on the right page.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from steakhouse.server.services.catalog import config_of
from steakhouse.store import participants as participant_store
from steakhouse.store import questionnaires as answer_store
from steakhouse.store.models import Participant, Trial
from steakhouse.store.trials import FINISHED
from steakhouse.store.types import utcnow
from steakhouse.study.config import StudyConfig
from steakhouse.study.questionnaires import QuestionnaireItem, answer_problems

Step = Literal["consent", "trial", "questionnaire", "complete"]


def items_for(config: StudyConfig, trial: Trial) -> tuple[QuestionnaireItem, ...]:
    """The items asked after this trial (none after the practice unless the study asks)."""
    if trial.practice and not (config.practice and config.practice.questionnaire):
        return ()
    return config.questionnaire.all_items


@dataclass(frozen=True, slots=True)
class TrialProgress:
    trial: Trial
    questionnaire: Literal["none", "pending", "done"]


@dataclass(frozen=True, slots=True)
class Progress:
    participant: Participant
    config: StudyConfig
    step: Step
    trial_id: str | None
    trials: list[TrialProgress] = field(default_factory=list)

    @property
    def finished_trials(self) -> int:
        return sum(1 for t in self.trials if t.trial.status in FINISHED)


def progress(session: Session, *, participant: Participant) -> Progress:
    """Where the participant stands; marks them completed once every step is done. Commits."""
    config = config_of(participant.study_version)
    answered = answer_store.answered_trial_ids(session, participant_id=participant.id)
    rows: list[TrialProgress] = []
    step: Step | None = None if participant.consented_at else "consent"
    current: str | None = None
    for trial in participant.trials:
        wants = bool(items_for(config, trial))
        state: Literal["none", "pending", "done"] = (
            "none" if not wants else ("done" if trial.id in answered else "pending")
        )
        rows.append(TrialProgress(trial=trial, questionnaire=state))
        if step is None and trial.status not in FINISHED:
            step, current = "trial", trial.id
        elif step is None and state == "pending":
            step, current = "questionnaire", trial.id
    if step is None:
        step = "complete"
        participant_store.mark_completed(session, participant=participant)
    participant.last_active_at = utcnow()
    session.commit()
    return Progress(participant=participant, config=config, step=step, trial_id=current, trials=rows)


def consent(session: Session, *, participant: Participant) -> Progress:
    participant_store.record_consent(session, participant=participant)
    return progress(session, participant=participant)


class QuestionnaireRejected(Exception):
    """The answers cannot be taken: `status` is the HTTP status, `detail` says why, and for
    invalid answers (422) `problems` maps each item id to what is wrong with its answer."""

    def __init__(self, status: int, detail: str, problems: Mapping[str, str] | None = None) -> None:
        super().__init__(detail)
        self.status = status
        self.detail = detail
        self.problems = dict(problems or {})


@dataclass(frozen=True, slots=True)
class SavedAnswers:
    answers: dict[str, int | float | str]
    created: bool


def submit_answers(
    session: Session, *, participant: Participant, trial: Trial, answers: Mapping[str, object]
) -> SavedAnswers:
    """Validate and store; the same answers again are accepted as is, different ones are 409."""
    config = config_of(participant.study_version)
    items = items_for(config, trial)
    if not items:
        raise QuestionnaireRejected(409, "this trial has no questionnaire")
    if participant.consented_at is None:
        raise QuestionnaireRejected(409, "consent first")
    if trial.status not in FINISHED:
        raise QuestionnaireRejected(409, f"the trial is not finished yet (status {trial.status})")
    problems = answer_problems(items, dict(answers))
    if problems:
        raise QuestionnaireRejected(422, "invalid questionnaire answers", problems)
    # Validated above: every value left is an int (scale) or a str (text); None means skipped.
    clean: dict[str, int | float | str] = {k: v for k, v in answers.items() if isinstance(v, int | float | str)}
    if answer_store.trial_answered(session, trial_id=trial.id):
        return _same_or_conflict(answer_store.answers_for_trial(session, trial_id=trial.id), clean)
    # Every item gets a row, a skipped optional one too (null): a blank answer is an answer,
    # so a questionnaire of optional items left blank moves the participant on.
    rows = {item.id: clean.get(item.id) for item in items}
    try:
        answer_store.save_answers(session, participant_id=participant.id, trial_id=trial.id, answers=rows)
        session.commit()
    except IntegrityError:  # a simultaneous post of this trial's answers won
        session.rollback()
        return _same_or_conflict(answer_store.answers_for_trial(session, trial_id=trial.id), clean)
    return SavedAnswers(answers=clean, created=True)


def _same_or_conflict(existing: dict[str, int | float | str], posted: Mapping[str, object]) -> SavedAnswers:
    if existing == dict(posted):
        return SavedAnswers(answers=existing, created=False)
    raise QuestionnaireRejected(409, "this trial's questionnaire was already answered differently")
