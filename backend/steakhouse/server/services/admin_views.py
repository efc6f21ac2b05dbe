"""What the admin API shows and does: studies, participants, counterbalance fill, exclusions."""

from __future__ import annotations

from collections.abc import Collection

from sqlalchemy.orm import Session

from steakhouse.domain.layout import Layout
from steakhouse.domain.state import WorldState, initial_state
from steakhouse.perception.fov import FovConfig, fov_table
from steakhouse.perception.knowledge import world_dict
from steakhouse.server.schemas.admin import (
    CounterbalanceFill,
    EventPage,
    EventPublic,
    OrderFill,
    ParticipantAdmin,
    StationTimings,
    StudyDetail,
    StudyPut,
    StudyPutResult,
    StudySummary,
    StudyVersionInfo,
    TrialAdmin,
    TrialDetail,
    TrialStart,
)
from steakhouse.server.schemas.text import json_controls
from steakhouse.server.services.catalog import config_of, store_config
from steakhouse.server.services.enrollment import active_cutoff
from steakhouse.store import participants as participant_store
from steakhouse.store import questionnaires as answer_store
from steakhouse.store import studies as study_store
from steakhouse.store import trials as trial_store
from steakhouse.store.models import Participant, Study, StudyVersion, Trial
from steakhouse.store.trials import FINISHED
from steakhouse.store.types import utcnow
from steakhouse.study.check import check_study
from steakhouse.study.config import parse_study, parse_study_text
from steakhouse.study.counterbalance import condition_orders, order_key
from steakhouse.study.errors import StudyError


def _summary(session: Session, study: Study, version: StudyVersion) -> StudySummary:
    counts = participant_store.count_by_version(session, study_id=study.id)
    return StudySummary(
        slug=study.slug,
        title=config_of(version).title,
        version=version.version,
        config_hash=version.config_hash,
        origin=version.origin,
        created_at=version.created_at,
        participants=sum(counts.values()),
        screened_out=participant_store.count_screened_out(session, study_id=study.id),
        warnings=list(version.warnings),
    )


def study_summaries(session: Session) -> list[StudySummary]:
    out = []
    for study in study_store.list_studies(session):
        version = study_store.current_version(session, study_id=study.id)
        if version is not None:
            out.append(_summary(session, study, version))
    return out


def _current(session: Session, study: Study) -> StudyVersion:
    version = study_store.current_version(session, study_id=study.id)
    if version is None:  # a study row is only ever created together with its first version
        raise LookupError(f"study {study.slug!r} has no config version")
    return version


def study_detail(session: Session, *, study: Study) -> StudyDetail:
    version = _current(session, study)
    counts = participant_store.count_by_version(session, study_id=study.id)
    config = config_of(version)
    return StudyDetail(
        **_summary(session, study, version).model_dump(),
        config=version.config,
        source_text=version.source_text,
        orders=[[c.label for c in order] for order in condition_orders(config)],
        versions=[
            StudyVersionInfo(
                version=v.version,
                config_hash=v.config_hash,
                origin=v.origin,
                created_at=v.created_at,
                participants=counts.get(v.id, 0),
            )
            for v in study.versions
        ],
    )


def put_study(
    session: Session,
    *,
    slug: str,
    body: StudyPut,
    layout_names: Collection[str],
    planner_names: Collection[str],
) -> StudyPutResult:
    """Validate and store a config; raises StudyError with every problem."""
    source = f"PUT /api/admin/studies/{slug}"
    if body.toml is not None:
        config = parse_study_text(body.toml, source=source)
    else:
        config = parse_study(body.config or {}, source=source)
    # TOML escapes (\u0000) can carry what the body's own text check never sees.
    control = json_controls(config.model_dump(mode="json"))
    if control is not None:
        where, char = control
        path = ".".join(map(str, where))
        raise StudyError([f"{source}: {path}: must not contain control characters (found U+{ord(char):04X})"])
    if config.slug != slug:
        raise StudyError([f"{source}: slug: {config.slug!r} does not match the URL's {slug!r}"])
    checked = check_study(config, source=source, layout_names=layout_names, planner_names=planner_names)
    stored = store_config(session, checked=checked, origin="admin", source_text=body.toml)
    session.commit()
    return StudyPutResult(
        slug=slug,
        version=stored.version.version,
        created=stored.created_study,
        changed=stored.changed,
        warnings=checked.warnings,
    )


def trial_admin(trial: Trial, answers: dict[str, int | float | str]) -> TrialAdmin:
    return TrialAdmin(
        trial_id=trial.id,
        position=trial.position,
        practice=trial.practice,
        planner=trial.planner,
        planner_params=dict(trial.planner_params),
        layout=trial.layout,
        view=trial.view,
        seed=trial.seed,
        status=trial.status,
        started_at=trial.started_at,
        ended_at=trial.ended_at,
        last_tick=trial.last_tick,
        metrics=trial.metrics,
        questionnaire=answers,
    )


def trial_detail(trial: Trial, answers: dict[str, int | float | str], layout: Layout) -> TrialDetail:
    """The trial with its start as the engine builds it: the dashboard's step 0 and timings."""
    start = initial_state(layout)
    truth = world_dict(layout, start)
    config = config_of(trial.participant.study_version)
    fov = fov_table(layout, FovConfig(degrees=config.fov_degrees)).tiles(start.human.pos, start.human.facing)
    return TrialDetail(
        **trial_admin(trial, answers).model_dump(),
        fov_degrees=config.fov_degrees,
        remember_seen=config.remember_seen,
        start=TrialStart(
            fov=sorted(fov, key=lambda p: (p[1], p[0])),
            state=start.to_dict(),
            truth=truth,
            kb=truth,  # the KB starts equal to the world (perception/knowledge.py, KnowledgeModel.initial)
            timings=StationTimings(cook_time=layout.cook_time, chop_time=layout.chop_time, wash_time=layout.wash_time),
        ),
    )


def participant_admin(session: Session, *, participant: Participant) -> ParticipantAdmin:
    config = config_of(participant.study_version)
    cutoff = active_cutoff(config, utcnow())
    orders = condition_orders(config)
    trials = [trial_admin(t, answer_store.answers_for_trial(session, trial_id=t.id)) for t in participant.trials]
    return ParticipantAdmin(
        participant_id=participant.id,
        external_ids=dict(participant.external_ids),
        status=participant_store.derived_status(participant, active_since=cutoff),
        study_version=participant.study_version.version,
        order_index=participant.order_index,
        order=[c.label for c in orders[participant.order_index]] if participant.order_index is not None else [],
        created_at=participant.created_at,
        last_active_at=participant.last_active_at,
        consented_at=participant.consented_at,
        completed_at=participant.completed_at,
        excluded=participant.excluded_at is not None,
        exclusion_reason=participant.exclusion_reason,
        check_result=participant.check_result,
        check_reason=participant.check_reason,
        check_rtt_ms=participant.check_rtt_ms,
        trials_done=sum(1 for t in participant.trials if t.status in FINISHED),
        trials_total=len(participant.trials),
        trials=trials,
    )


def participants_admin(session: Session, *, study: Study) -> list[ParticipantAdmin]:
    return [
        participant_admin(session, participant=p)
        for p in participant_store.list_participants(session, study_id=study.id)
    ]


def counterbalance(session: Session, *, study: Study) -> CounterbalanceFill:
    version = _current(session, study)
    config = config_of(version)
    fill = participant_store.order_fill(session, study_id=study.id, active_since=active_cutoff(config, utcnow()))
    rows = []
    for index, order in enumerate(condition_orders(config)):
        entry = fill.get(order_key(order), {})
        completed, in_progress = entry.get("completed", 0), entry.get("in_progress", 0)
        rows.append(
            OrderFill(
                order_index=index,
                order=[c.label for c in order],
                completed=completed,
                in_progress=in_progress,
                abandoned=entry.get("abandoned", 0),
                excluded=entry.get("excluded", 0),
                counted=completed + in_progress,
            )
        )
    counted = [r.counted for r in rows]
    return CounterbalanceFill(
        study=study.slug,
        version=version.version,
        scheme=config.counterbalance,
        orders=rows,
        spread=max(counted) - min(counted),
    )


def exclude(session: Session, *, participant: Participant, reason: str) -> ParticipantAdmin:
    participant_store.exclude(session, participant=participant, reason=reason)
    session.commit()
    return participant_admin(session, participant=participant)


def events_page(session: Session, *, trial: Trial, layout: Layout, after_tick: int, limit: int) -> EventPage:
    """A page of stored ticks, each with the world's KB-variable statuses after it (the truth
    column of the dashboard's KB overlay), computed here by the engine's own perception code."""
    events = trial_store.list_events(session, trial_id=trial.id, after_tick=after_tick, limit=limit)

    def truth(payload: dict) -> dict[str, str] | None:
        state = payload.get("state")
        return world_dict(layout, WorldState.from_dict(state)) if isinstance(state, dict) else None

    return EventPage(
        trial_id=trial.id,
        events=[
            EventPublic(tick=e.tick, payload=e.payload, created_at=e.created_at, truth=truth(e.payload)) for e in events
        ],
        next_after_tick=events[-1].tick if len(events) == limit else None,
    )
