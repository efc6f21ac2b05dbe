"""Startup: a bad study file stops `steakhouse serve` with a clear message; a contract planner
the engine lacks runs as greedy, recorded on the trial."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from steakhouse.server.services.catalog import store_config
from steakhouse.server.services.enrollment import enroll
from steakhouse.server.services.trial_params import trial_runtime
from steakhouse.store.db import Database
from steakhouse.store.migrate import upgrade
from steakhouse.study.check import load_checked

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


def test_missing_contract_planner_is_mapped_to_greedy_and_recorded(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'db.sqlite'}"
    upgrade(url)
    engine_without = ("greedy",)  # as before the planner issue landed
    layouts = {p.stem for p in (REPO / "layouts").glob("*.toml")}
    checked = load_checked(REPO / "studies" / "paper_2x2.toml", layout_names=layouts, planner_names=engine_without)
    assert len(checked.warnings) == 2
    db = Database(url)
    try:
        with db.session() as session:
            store_config(session, checked=checked, origin="test", source_text=None)
            session.commit()
            entry = enroll(
                session,
                slug="paper_2x2",
                external_ids={"participant": "m"},
                planner_names=engine_without,
            )
            trials = entry.participant.trials
            main = [t for t in trials if not t.practice]
            assert {t.planner for t in main} == {"fov_aware", "baseline"}
            assert {t.planner_effective for t in main} == {"greedy"}
            assert main[0].planner_params  # the study's parameters stay on record
            runtime = trial_runtime(session, trial_id=main[0].id)
            assert runtime is not None
            assert runtime.planner_effective == "greedy" and runtime.planner_params == {}
            assert (runtime.fov_degrees, runtime.kb_delay, runtime.horizon) == (120, 3, 400)
            practice = trial_runtime(session, trial_id=trials[0].id)
            assert practice is not None and practice.horizon == 200
    finally:
        db.dispose()
