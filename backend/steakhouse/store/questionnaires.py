"""Data access for questionnaire answers: one row per trial x item."""

from __future__ import annotations

from collections.abc import Mapping

from sqlalchemy import select
from sqlalchemy.orm import Session

from steakhouse.store.models import QuestionnaireAnswer

AnswerValue = int | float | str


def answers_for_trial(session: Session, *, trial_id: str) -> dict[str, AnswerValue]:
    rows = session.scalars(
        select(QuestionnaireAnswer).where(QuestionnaireAnswer.trial_id == trial_id).order_by(QuestionnaireAnswer.id)
    )
    answers: dict[str, AnswerValue] = {}
    for row in rows:
        if row.value_text is not None:
            answers[row.item_id] = row.value_text
        elif row.value_number is not None:
            number = row.value_number
            answers[row.item_id] = int(number) if float(number).is_integer() else number
    return answers


def answered_trial_ids(session: Session, *, participant_id: str) -> set[str]:
    return set(
        session.scalars(
            select(QuestionnaireAnswer.trial_id).where(QuestionnaireAnswer.participant_id == participant_id).distinct()
        )
    )


def save_answers(
    session: Session,
    *,
    participant_id: str,
    trial_id: str,
    answers: Mapping[str, AnswerValue],
) -> None:
    for item_id, value in answers.items():
        is_text = isinstance(value, str)
        session.add(
            QuestionnaireAnswer(
                participant_id=participant_id,
                trial_id=trial_id,
                item_id=item_id,
                value_text=value if is_text else None,
                value_number=None if is_text else float(value),
            )
        )
    session.flush()
