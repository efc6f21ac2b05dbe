"""The dashboard's pilot says why it cannot run, before it starts when it can tell, and after a
failure with the child's own reason; a reloaded dashboard finds the study's pilots again."""

from __future__ import annotations

from pathlib import Path

from steakhouse.server.services.pilots import _last_lines, pilot_problem
from steakhouse.server.settings import Settings

from tests.cli.test_pilot import QUICK
from tests.utils.db import fresh_database
from tests.utils.server import live_server

REPO = Path(__file__).resolve().parents[2]


def test_the_cause_printed_after_a_progress_bar_is_kept() -> None:
    # tqdm leaves its line open: the CLI's message lands on the bar's line, which used to be
    # dropped whole, leaving only "steakhouse pilot exited with 1".
    stderr = (
        "pilot demo:   0%|          | 0/3 [00:00<?, ?participant/s]\r"
        "pilot demo: 100%|##########| 3/3 [01:30<00:00, 30.0s/participant]"
        "steakhouse pilot: within factor 'planner' has only the level ['fov_aware']\n"
    )
    assert _last_lines(stderr) == "steakhouse pilot: within factor 'planner' has only the level ['fov_aware']"


def test_pilot_problem_before_starting(tmp_path: Path) -> None:
    assert pilot_problem("demo", Settings(studies_dir=REPO / "studies")) is None  # one planner, two layouts
    assert "is not in" in (pilot_problem("elsewhere", Settings(studies_dir=REPO / "studies")) or "")
    fixed = tmp_path / "fixed"
    fixed.mkdir()
    one_cell = QUICK.replace('slug = "quick"', 'slug = "onecell"')
    one_cell = one_cell.replace('layout = ["island_1", "u_shaped_3"]', 'layout = ["island_1"]')
    one_cell = one_cell.replace('planner = ["greedy", "fov_aware"]', 'planner = ["greedy"]')
    one_cell = one_cell.replace("[planners.fov_aware]\nn_rollouts = 1\nrollout_depth = 4\n", "")
    (fixed / "onecell.toml").write_text(one_cell, encoding="utf-8")
    problem = pilot_problem("onecell", Settings(studies_dir=fixed)) or ""
    assert "varies neither planner nor layout" in problem, (problem, one_cell)


def test_routes_refuse_early_and_list_the_study_pilots(tmp_path: Path) -> None:
    studies = tmp_path / "studies"
    studies.mkdir()
    (studies / "quick.toml").write_text(QUICK, encoding="utf-8")
    dashboard_only = QUICK.replace('slug = "quick"', 'slug = "pasted"')
    with (
        fresh_database("sqlite", tmp_path, None) as url,
        live_server(url, studies_dir=studies, data_dir=tmp_path / "data") as server,
        server.client(headers=server.admin_headers) as http,
    ):
        assert http.put("/api/admin/studies/pasted", json={"toml": dashboard_only}).status_code in (200, 201)
        refused = http.post("/api/admin/studies/pasted/pilots", json={"n": 2})
        assert refused.status_code == 409
        assert "is not in" in refused.json()["detail"]
        assert http.get("/api/admin/studies/pasted/pilots").json() == []
        assert http.get("/api/admin/studies/quick/pilots").json() == []
