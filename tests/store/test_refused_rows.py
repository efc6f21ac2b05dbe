"""Rows the database refuses for good (a value its column type cannot hold) are kept on disk and
hold back no other trial's rows, on SQLite and PostgreSQL; an outage still raises (the rows wait
in memory and are retried)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy.exc import OperationalError
from steakhouse.server.game.quarantine import is_data_error
from steakhouse.server.game.storage import TrialStorage, Write
from steakhouse.server.settings import Settings
from steakhouse.store import studies, trials
from steakhouse.store.db import Database
from steakhouse.study.config import parse_study_text

from tests.store.test_store_data import make_participant
from tests.utils.studies import MINIMAL


def rows(ticks: range, **extra: Any) -> list[dict[str, Any]]:
    return [{"tick": t, "payload": {"tick": t, **extra}} for t in ticks]


def stored(db: Database, trial_id: str) -> tuple[list[int], int | None]:
    with db.session() as s:
        trial = trials.get_trial(s, trial_id=trial_id)
        assert trial is not None
        return [e.tick for e in trials.list_events(s, trial_id=trial_id, limit=100)], trial.last_tick


@pytest.fixture
def storage(db: Database, tmp_path: Path) -> TrialStorage:
    for suffix in ("a", "b"):
        make_participant(db, suffix=suffix)
    return TrialStorage(db, Settings(data_dir=tmp_path), planner_names=())


def test_one_trials_refused_rows_go_to_quarantine_and_the_others_are_written(
    db: Database, storage: TrialStorage, tmp_path: Path
) -> None:
    lease_a, _ = storage.acquire("t_a", "me")
    lease_b, _ = storage.acquire("t_b", "me")
    good = Write("t_a", rows(range(3)), {"tick": 2}, 2, lease_a)
    # A set is no JSON value: the database layer refuses the row on either backend.
    bad = Write("t_b", rows(range(2)) + rows(range(2, 3), poison={1, 2}), {"tick": 2}, 2, lease_b)
    assert storage.write([good, bad]) == set()
    assert stored(db, "t_a") == ([0, 1, 2], 2)
    assert stored(db, "t_b") == ([], None)  # the resume point stays with the stored rows
    lines = [json.loads(line) for line in (tmp_path / "quarantine" / "t_b.jsonl").read_text().splitlines()]
    assert [line["row"]["tick"] for line in lines] == [0, 1, 2]
    assert lines[2]["row"]["payload"]["poison"] == "{1, 2}" and "TypeError" in lines[2]["error"]
    assert storage.quarantine.rows == 3
    # The next rows of both trials are written as usual.
    assert storage.write([Write("t_a", rows(range(3, 5)), {"tick": 4}, 4, lease_a)]) == set()
    assert storage.write([Write("t_b", rows(range(3, 5)), {"tick": 4}, 4, lease_b)]) == set()
    assert stored(db, "t_a") == ([0, 1, 2, 3, 4], 4)
    assert stored(db, "t_b") == ([3, 4], 4)


def test_postgresql_refuses_a_nul_character_and_the_trial_still_ends(
    db: Database, storage: TrialStorage, tmp_path: Path
) -> None:
    if db.engine.dialect.name != "postgresql":
        pytest.skip("SQLite stores NUL characters in text")
    with db.session() as s:  # the end computes the participant's next step from the study config
        study = studies.get_study(s, slug="s")
        assert study is not None
        version = studies.current_version(s, study_id=study.id)
        assert version is not None
        version.config = parse_study_text(MINIMAL).model_dump(mode="json")
        s.commit()
    lease, _ = storage.acquire("t_a", "me")
    assert storage.write([Write("t_a", rows(range(2)), {"tick": 1}, 1, lease)]) == set()
    last = Write("t_a", rows(range(2, 4), note="nul\x00here"), {"tick": 3}, 3, lease)
    message = storage.finish(last, participant_id="p_a", status="done", orders=4, extra={})
    assert message["type"] == "trial_end"
    with db.session() as s:
        trial = trials.get_trial(s, trial_id="t_a")
        assert trial is not None and trial.status == "done"
        assert trial.metrics is not None and trial.metrics["quarantined_rows"] == 2
    assert stored(db, "t_a")[0] == [0, 1]
    kept = (tmp_path / "quarantine" / "t_a.jsonl").read_text().splitlines()
    assert len(kept) == 2 and "DataError" in json.loads(kept[0])["error"]


def test_an_outage_is_not_a_data_error() -> None:
    outage = OperationalError("SELECT 1", {}, ConnectionRefusedError("connection refused"))
    assert not is_data_error(outage)
    assert not is_data_error(ConnectionResetError())
    assert is_data_error(TypeError("Object of type set is not JSON serializable"))


def test_a_database_that_is_down_still_raises_and_quarantines_nothing(tmp_path: Path) -> None:
    db = Database("postgresql+psycopg://nobody@127.0.0.1:1/none?connect_timeout=2")
    storage = TrialStorage(db, Settings(data_dir=tmp_path), planner_names=())
    from steakhouse.store.leases import Lease

    try:
        with pytest.raises(OperationalError):
            storage.write([Write("t_x", rows(range(2)), {"tick": 1}, 1, Lease("t_x", "me", 1))])
    finally:
        db.dispose()
    assert not (tmp_path / "quarantine").exists()


def test_a_row_encoded_at_its_tick_is_kept_as_its_json(tmp_path: Path) -> None:
    """The game loop hands over each row's payload already encoded (json_text.fragment): the
    quarantine file has the row itself, not the wrapper's repr."""
    from steakhouse.json_text import fragment
    from steakhouse.server.game.quarantine import Quarantine

    quarantine = Quarantine(tmp_path / "q")
    row = {"tick": 7, "payload": fragment({"tick": 7, "kb": {"grill_0": "empty"}, "fov": [[1, 2]]})}
    path = quarantine.keep("t_z", [row], lease_epoch=3, error=ValueError("refused"))
    (line,) = [json.loads(text) for text in path.read_text().splitlines()]
    assert line["row"] == {"tick": 7, "payload": {"tick": 7, "kb": {"grill_0": "empty"}, "fov": [[1, 2]]}}
    assert line["lease_epoch"] == 3 and "ValueError: refused" in line["error"]
