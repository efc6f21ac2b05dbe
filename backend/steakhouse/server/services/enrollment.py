"""Entering a study: resume by recruitment id, or assign a counterbalanced order and trials.

Concurrency: a new participant is created inside one transaction that first takes the study's
lock (store.studies.lock_study), then re-checks the recruitment id, counts the order fill and
inserts. Two simultaneous entries therefore see each other's rows, and cannot both take the
last free slot of an order; the unique (study, recruitment id) key backs up the resume check.

Screening: a recruitment id that fails the browser check before consent is kept as a
participant without an order (`screen_out`), so it never counts towards the fill. It takes an
order only once it passes (`enroll` with the passed check), chosen from the fill at that moment.
"""

from __future__ import annotations

import secrets
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy.orm import Session

from steakhouse.server.services.auth import hash_token, new_token
from steakhouse.server.services.catalog import config_of
from steakhouse.store import participants as participant_store
from steakhouse.store import studies as study_store
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant, Study, StudyVersion
from steakhouse.store.participants import CheckRecord
from steakhouse.store.types import utcnow
from steakhouse.study.config import Condition, StudyConfig
from steakhouse.study.counterbalance import choose_order, condition_orders, order_key

# Which recruitment id identifies a person, in order of preference. Other ids (STUDY_ID,
# SESSION_ID, ...) are kept with the participant but do not decide who they are: Prolific gives a
# returning participant a new SESSION_ID.
IDENTITY_KEYS: tuple[str, ...] = ("PROLIFIC_PID", "participant")
# (recruitment id, trial position) -> the trial's seed; only a pilot's server gives one
# (server/game/sim_clock.py), everywhere else a trial's seed is random.
TrialSeed = Callable[[str, int], int]


class StudyNotFound(LookupError):
    pass


class MissingIdentity(ValueError):
    pass


class ScreenedOut(PermissionError):
    """This recruitment id failed the browser check and has not passed it since."""

    def __init__(self, reason: str | None) -> None:
        super().__init__(reason or "failed the browser check")
        self.reason = reason


@dataclass(frozen=True, slots=True)
class Enrollment:
    participant: Participant
    token: str
    resumed: bool


def identity_of(external_ids: Mapping[str, str]) -> str:
    for key in IDENTITY_KEYS:
        value = external_ids.get(key)
        if value:
            return f"{key}:{value}"
    raise MissingIdentity(f"external_ids needs one of: {', '.join(IDENTITY_KEYS)}")


def order_counts(
    session: Session, *, study_id: int, orders: list[tuple[Condition, ...]], active_since: datetime
) -> list[int]:
    """Participants holding each order: valid completions plus recently active sessions."""
    fill = participant_store.order_fill(session, study_id=study_id, active_since=active_since)
    counts = []
    for order in orders:
        entry = fill.get(order_key(order), {})
        counts.append(entry.get("completed", 0) + entry.get("in_progress", 0))
    return counts


def active_cutoff(config: StudyConfig, now: datetime) -> datetime:
    return now - timedelta(minutes=config.session_timeout_minutes)


# Tokens kept per participant: re-entry hands out a new one each time, and a page still open
# in another tab keeps working with one of the last few; older ones are deleted.
TOKENS_KEPT = 5


def _resume(session: Session, participant: Participant, check: CheckRecord | None) -> Enrollment:
    if check is not None:
        participant_store.record_check(session, participant=participant, check=check)
    token = new_token()
    token_hash = hash_token(token)
    participant_store.add_token(session, participant_id=participant.id, token_hash=token_hash)
    participant_store.prune_tokens(session, participant_id=participant.id, newest_hash=token_hash, keep=TOKENS_KEPT)
    participant.last_active_at = utcnow()
    session.commit()
    return Enrollment(participant=participant, token=token, resumed=True)


def _locked_lookup(session: Session, *, study: Study, key: str) -> Participant | None:
    """Take the study's enrolment lock, then look the recruitment id up again."""
    # End any read transaction so the lock is the first statement of a fresh one (SQLite
    # cannot upgrade a stale read snapshot to a write without failing).
    session.commit()
    study_store.lock_study(session, study_id=study.id)
    return participant_store.get_by_external_key(session, study_id=study.id, external_key=key)


def _screened_out(participant: Participant | None) -> bool:
    return participant is not None and participant.status == participant_store.SCREENED_OUT


def enroll(
    session: Session,
    *,
    slug: str,
    external_ids: Mapping[str, str],
    planner_names: Collection[str],
    check: CheckRecord | None = None,
    trial_seed: TrialSeed | None = None,
) -> Enrollment:
    """Resume, or assign an order and trials. `check` is a passed browser check: it is stored
    with the participant, and it is what lets a participant screened out earlier take an order
    now (without one, such a participant is refused with ScreenedOut)."""
    study = study_store.get_study(session, slug=slug)
    if study is None:
        raise StudyNotFound(slug)
    key = identity_of(external_ids)
    existing = participant_store.get_by_external_key(session, study_id=study.id, external_key=key)
    if existing is not None and not _screened_out(existing):
        return _resume(session, existing, check)
    # Turned away by the check, and the study still checks: only a passed check lets them in.
    if _screened_out(existing) and check is None and _checks(session, study):
        raise ScreenedOut(existing.check_reason if existing else None)
    existing = _locked_lookup(session, study=study, key=key)
    if existing is not None and not _screened_out(existing):  # a simultaneous entry got here first
        return _resume(session, existing, check)
    if existing is not None and check is None and _checks(session, study):
        session.rollback()
        raise ScreenedOut(existing.check_reason)
    participant = _assign(
        session,
        study=study,
        external_key=key,
        external_ids=external_ids,
        planners=planner_names,
        existing=existing,
        trial_seed=trial_seed,
    )
    if check is not None:
        participant_store.record_check(session, participant=participant, check=check)
    token = new_token()
    participant_store.add_token(session, participant_id=participant.id, token_hash=hash_token(token))
    session.commit()
    return Enrollment(participant=participant, token=token, resumed=False)


def screen_out(session: Session, *, slug: str, external_ids: Mapping[str, str], check: CheckRecord) -> Participant:
    """Record a failed browser check. A new recruitment id becomes a screened-out participant
    with no order and no trials, so it takes no counterbalancing slot; one that already holds
    an order (it entered before) keeps it, and only the check's figures are updated."""
    study = study_store.get_study(session, slug=slug)
    if study is None:
        raise StudyNotFound(slug)
    key = identity_of(external_ids)
    participant = participant_store.get_by_external_key(session, study_id=study.id, external_key=key)
    if participant is None:
        participant = _locked_lookup(session, study=study, key=key)
    if participant is None:
        participant = _new_participant(
            session, study=study, version=_version(session, study), external_key=key, external_ids=external_ids
        )
    participant_store.record_check(session, participant=participant, check=check)
    session.commit()
    return participant


def _new_participant(
    session: Session,
    *,
    study: Study,
    version: StudyVersion,
    external_key: str,
    external_ids: Mapping[str, str],
    order: tuple[int, str] | None = None,
) -> Participant:
    """A new participant holding `order` (index, key), or none (screened out)."""
    return participant_store.create_participant(
        session,
        participant_id=f"p_{secrets.token_hex(8)}",
        study_id=study.id,
        study_version_id=version.id,
        external_key=external_key,
        external_ids=dict(external_ids),
        order_index=order[0] if order else None,
        order_key=order[1] if order else None,
    )


def _checks(session: Session, study: Study) -> bool:
    """The study's current config asks for the browser check (it may have been switched off
    since someone was screened out; then they enter like anyone else)."""
    return config_of(_version(session, study)).requirements.check


def _version(session: Session, study: Study) -> StudyVersion:
    version = study_store.current_version(session, study_id=study.id)
    if version is None:
        raise StudyNotFound(study.slug)
    return version


def _assign(
    session: Session,
    *,
    study: Study,
    external_key: str,
    external_ids: Mapping[str, str],
    planners: Collection[str],
    existing: Participant | None,
    trial_seed: TrialSeed | None = None,
) -> Participant:
    """The least-filled order and its trials, for a new participant or a screened-out one
    (who enrols under the current config version, like a new one)."""
    version = _version(session, study)
    config = config_of(version)
    orders = condition_orders(config)
    counts = order_counts(session, study_id=study.id, orders=orders, active_since=active_cutoff(config, utcnow()))
    index = choose_order(counts)
    if existing is None:
        participant = _new_participant(
            session,
            study=study,
            version=version,
            external_key=external_key,
            external_ids=external_ids,
            order=(index, order_key(orders[index])),
        )
    else:
        participant = existing
        participant.study_version_id = version.id
        participant.external_ids = dict(external_ids)
        participant_store.give_order(
            session, participant=participant, order_index=index, order_key=order_key(orders[index])
        )
    _create_trials(
        session,
        participant=participant,
        config=config,
        order=orders[index],
        planners=planners,
        seed_of=(lambda position: trial_seed(external_key, position)) if trial_seed else None,
    )
    return participant


def _create_trials(
    session: Session,
    *,
    participant: Participant,
    config: StudyConfig,
    order: tuple[Condition, ...],
    planners: Collection[str],
    seed_of: Callable[[int], int] | None = None,
) -> None:
    measured = [(condition, config.view_of(condition)) for condition in order]
    plan: list[tuple[bool, str, str, str]] = []
    if config.practice is not None:
        # Practice in the view the participant meets first, unless the study fixes one.
        view = config.practice.view or measured[0][1]
        plan.append((True, config.practice.planner, config.practice.layout, view))
    # Blocked repetitions: a condition's trials come one after another, in the assigned order.
    for condition, view in measured:
        plan.extend([(False, condition.planner, condition.layout, view)] * config.trials_per_condition)
    missing = sorted({planner for _, planner, _, _ in plan} - set(planners))
    if missing:  # the study was checked at startup, so only a registry change can cause this
        raise ValueError(f"study {config.slug!r} needs planners this engine lacks: {', '.join(missing)}")
    for position, (practice, planner, layout, view) in enumerate(plan):
        trial_store.create_trial(
            session,
            trial_id=f"t_{secrets.token_hex(8)}",
            participant_id=participant.id,
            position=position,
            practice=practice,
            planner=planner,
            planner_params=config.planner_params(planner),
            layout=layout,
            view=view,
            seed=secrets.randbits(63) if seed_of is None else seed_of(position),
        )
