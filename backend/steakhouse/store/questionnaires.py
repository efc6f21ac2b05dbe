"""Data access for questionnaire answers: one row per trial x item."""

from __future__ import annotations

from collections.abc import Collection, Mapping

from sqlalchemy import select
from sqlalchemy.orm import Session

from steakhouse.store.models import QuestionnaireAnswer

AnswerValue = int | float | str


def _value(row: QuestionnaireAnswer) -> AnswerValue | None:
    if row.value_text is not None:
        return row.value_text
    if row.value_number is not None:
        number = row.value_number
        return int(number) if float(number).is_integer() else number
    return None


def answers_for_trials(session: Session, *, trial_ids: Collection[str]) -> dict[str, dict[str, AnswerValue]]:
    """trial id -> item id -> answer, for many trials in one query (trials without: absent)."""
    if not trial_ids:
        return {}
    rows = session.scalars(
        select(QuestionnaireAnswer)
        .where(QuestionnaireAnswer.trial_id.in_(list(trial_ids)))
        .order_by(QuestionnaireAnswer.id)
    )
    out: dict[str, dict[str, AnswerValue]] = {}
    for row in rows:
        value = _value(row)
        if value is not None:
            out.setdefault(row.trial_id, {})[row.item_id] = value
    return out


def answers_for_trial(session: Session, *, trial_id: str) -> dict[str, AnswerValue]:
    return answers_for_trials(session, trial_ids=[trial_id]).get(trial_id, {})


def trial_answered(session: Session, *, trial_id: str) -> bool:
    """Whether this trial's questionnaire was submitted (skipped items count: stored as nulls)."""
    found = session.scalar(select(QuestionnaireAnswer.id).where(QuestionnaireAnswer.trial_id == trial_id).limit(1))
    return found is not None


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
    answers: Mapping[str, AnswerValue | None],
) -> None:
    """One row per item; None (an optional item left blank) is a row with neither value, so a
    questionnaire whose every answer is blank is still answered."""
    for item_id, value in answers.items():
        is_text = isinstance(value, str)
        session.add(
            QuestionnaireAnswer(
                participant_id=participant_id,
                trial_id=trial_id,
                item_id=item_id,
                value_text=value if is_text else None,
                value_number=None if is_text or value is None else float(value),
            )
        )
    session.flush()
