"""Startup: a bad study file stops `steakhouse serve` with a clear message; a contract planner
the engine lacks runs as greedy, recorded on the trial."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from steakhouse.agents.registry import planner_names
from steakhouse.server.services.catalog import store_config
from steakhouse.server.services.enrollment import enroll
from steakhouse.server.services.trial_params import trial_runtime
from steakhouse.store.db import Database
from steakhouse.store.migrate import upgrade
from steakhouse.study.check import load_checked
from steakhouse.study.errors import StudyError

from tests.utils.server import REPO


def test_serve_refuses_an_invalid_study_and_names_the_problem(tmp_path: Path) -> None:
    studies = tmp_path / "studies"
    studies.mkdir()
    text = (REPO / "studies" / "demo.toml").read_text().replace("kb_delay", "kb_dealy")
    (studies / "demo.toml").write_text(text)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "serve",
            "--database-url",
            f"sqlite:///{tmp_path / 'x.db'}",
            "--studies-dir",
            str(studies),
            "--port",
            "0",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 1
    assert "cannot start, invalid configuration" in result.stderr
    assert f"{studies / 'demo.toml'}: kb_dealy: unknown key" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_trial_runs_the_planner_it_was_assigned_with_its_parameters(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'db.sqlite'}"
    upgrade(url)
    layouts = {p.stem for p in (REPO / "layouts").glob("*.toml")}
    paper = REPO / "studies" / "paper_2x2.toml"
    with pytest.raises(StudyError, match="unknown planner 'fov_aware'"):  # no substitute, ever
        load_checked(paper, layout_names=layouts, planner_names=("greedy",))
    checked = load_checked(paper, layout_names=layouts, planner_names=planner_names())
    db = Database(url)
    try:
        with db.session() as session:
            store_config(session, checked=checked, origin="test", source_text=None)
            session.commit()
            entry = enroll(session, slug="paper_2x2", external_ids={"participant": "m"}, planner_names=planner_names())
            trials = entry.participant.trials
            main = [t for t in trials if not t.practice]
            assert {t.planner for t in main} == {"fov_aware", "baseline"}
            runtime = trial_runtime(session, trial_id=main[0].id)
            assert runtime is not None
            assert runtime.planner == main[0].planner
            assert runtime.planner_params == checked.config.planner_params(main[0].planner) != {}
            assert (runtime.fov_degrees, runtime.kb_delay, runtime.horizon) == (120, 3, 400)
            practice = trial_runtime(session, trial_id=trials[0].id)
            assert practice is not None and practice.horizon == 200
    finally:
        db.dispose()
