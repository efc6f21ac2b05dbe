"""The data-access functions on both databases: trials, events, answers, UTC timestamps."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy.exc import IntegrityError
from steakhouse.store import participants, questionnaires, studies, trials
from steakhouse.store.db import Database
from steakhouse.store.models import Participant
from steakhouse.store.types import utcnow

TRIAL = "t_a"


def make_participant(db: Database, *, suffix: str = "a", order: str = "o0") -> str:
    """A participant p_<suffix> with one trial t_<suffix>; returns the participant id."""
    with db.session() as s:
        study = studies.get_study(s, slug="s") or studies.create_study(s, slug="s")
        version = studies.current_version(s, study_id=study.id) or studies.add_version(
            s, study=study, config={}, config_hash="h", origin="test", source_text=None, warnings=[]
        )
        p = participants.create_participant(
            s,
            participant_id=f"p_{suffix}",
            study_id=study.id,
            study_version_id=version.id,
            external_key=f"participant:{suffix}",
            external_ids={"participant": suffix},
            order_index=0,
            order_key=order,
        )
        trials.create_trial(
            s,
            trial_id=f"t_{suffix}",
            participant_id=p.id,
            position=0,
            practice=False,
            planner="fov_aware",
            planner_params={"n": 1},
            layout="island_1",
            seed=2**63 - 1,
        )
        s.commit()
        return p.id


def test_trial_lifecycle_and_events(db: Database) -> None:
    pid = make_participant(db)
    with db.session() as s:
        assert trials.get_trial_for_participant(s, trial_id=TRIAL, participant_id=pid)
        assert trials.get_trial_for_participant(s, trial_id=TRIAL, participant_id="other") is None
        trial = trials.update_trial_progress(s, trial_id=TRIAL, status="running", last_tick=0)
        started = trial.started_at
        written = trials.append_events(
            s, trial_id=TRIAL, rows=[{"tick": t, "payload": {"kb_gap": t % 3}} for t in range(50)]
        )
        trials.update_trial_progress(s, trial_id=TRIAL, last_tick=49, last_state={"tick": 49})
        s.commit()
        assert written == 50
    with db.session() as s:
        trial = trials.get_trial(s, trial_id=TRIAL)
        assert trial is not None
        assert (trial.status, trial.last_tick, trial.last_state) == ("running", 49, {"tick": 49})
        assert trial.started_at == started and trial.started_at.tzinfo is UTC
        assert trial.seed == 2**63 - 1
        page = trials.list_events(s, trial_id=TRIAL, after_tick=9, limit=5)
        assert [e.tick for e in page] == [10, 11, 12, 13, 14]
        assert page[0].payload == {"kb_gap": 1}
        trials.finish_trial(s, trial_id=TRIAL, status="done", metrics={"timesteps": 50})
        s.commit()
        assert trial.ended_at is not None and trial.ended_at >= trial.started_at
        with pytest.raises(ValueError, match="already ended"):
            trials.finish_trial(s, trial_id=TRIAL, status="abandoned", metrics={})
        with pytest.raises(ValueError, match="already done"):
            trials.update_trial_progress(s, trial_id=TRIAL, status="running")


def test_a_tick_is_written_once(db: Database) -> None:
    make_participant(db)
    with db.session() as s:
        trials.append_events(s, trial_id=TRIAL, rows=[{"tick": 1, "payload": {}}])
        s.commit()
        with pytest.raises(IntegrityError):
            trials.append_events(s, trial_id=TRIAL, rows=[{"tick": 1, "payload": {}}])
            s.commit()


def test_bad_statuses_are_refused(db: Database) -> None:
    make_participant(db)
    with db.session() as s:
        with pytest.raises(ValueError, match="unknown trial status"):
            trials.update_trial_progress(s, trial_id=TRIAL, status="walking")
        with pytest.raises(ValueError, match="finish_trial"):
            trials.update_trial_progress(s, trial_id=TRIAL, status="done")
        with pytest.raises(ValueError):
            trials.finish_trial(s, trial_id=TRIAL, status="running", metrics={})


def test_order_fill_buckets(db: Database) -> None:
    ids = [make_participant(db, suffix=str(i), order=f"o{i % 2}") for i in range(6)]
    now = utcnow()
    with db.session() as s:
        rows = {pid: s.get(Participant, pid) for pid in ids}
        participants.mark_completed(s, participant=rows[ids[0]])
        participants.exclude(s, participant=rows[ids[1]], reason="failed attention check")
        rows[ids[2]].last_active_at = now - timedelta(hours=3)
        s.commit()
        fill = participants.order_fill(s, study_id=rows[ids[0]].study_id, active_since=now - timedelta(hours=1))
    assert fill["o0"] == {"completed": 1, "in_progress": 1, "abandoned": 1, "excluded": 0}
    assert fill["o1"] == {"completed": 0, "in_progress": 2, "abandoned": 0, "excluded": 1}


def test_answers_round_trip(db: Database) -> None:
    pid = make_participant(db)
    with db.session() as s:
        questionnaires.save_answers(s, participant_id=pid, trial_id=TRIAL, answers={"trust": 5, "note": "fine"})
        s.commit()
        assert questionnaires.answers_for_trial(s, trial_id=TRIAL) == {"trust": 5, "note": "fine"}
        assert questionnaires.answered_trial_ids(s, participant_id=pid) == {TRIAL}


def test_naive_datetimes_are_refused(db: Database) -> None:
    pid = make_participant(db)
    with db.session() as s:
        s.get(Participant, pid).last_active_at = datetime(2024, 1, 1)
        with pytest.raises(Exception, match="naive datetime"):
            s.commit()
