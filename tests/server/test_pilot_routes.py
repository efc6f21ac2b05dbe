"""The dashboard's simulated pilot: started over the admin API, run in a child process on a
server of its own, its analysis and report fetched back; the study's real data untouched."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tests.cli.test_pilot import QUICK
from tests.utils.db import fresh_database
from tests.utils.server import live_server


@pytest.fixture
def quick_studies(tmp_path: Path) -> Path:
    directory = tmp_path / "studies"
    directory.mkdir()
    (directory / "quick.toml").write_text(QUICK, encoding="utf-8")
    return directory


def test_a_pilot_runs_from_the_admin_api(quick_studies: Path, tmp_path: Path) -> None:
    with (
        fresh_database("sqlite", tmp_path, None) as url,
        live_server(url, studies_dir=quick_studies, data_dir=tmp_path / "data") as server,
        server.client(headers=server.admin_headers) as http,
    ):
        assert http.post("/api/admin/studies/quick/pilots", json={"n": 1}).status_code == 422
        refused = http.post("/api/admin/studies/quick/pilots", json={"n": 2, "human": "slow"})
        assert refused.status_code == 422 and "cannot play a pilot" in refused.text
        bad = http.post("/api/admin/studies/quick/pilots", json={"n": 2, "human": "epsilon", "population": ["x"]})
        assert bad.status_code == 422
        assert http.post("/api/admin/studies/nope/pilots", json={"n": 2}).status_code == 404
        started = http.post("/api/admin/studies/quick/pilots", json={"n": 2, "seed": 3})
        assert started.status_code == 202, started.text
        pilot = started.json()
        assert pilot["status"] == "running" and pilot["n"] == 2
        assert http.post("/api/admin/studies/quick/pilots", json={"n": 2}).status_code == 409
        deadline = time.monotonic() + 400
        while pilot["status"] == "running" and time.monotonic() < deadline:
            time.sleep(1.0)
            pilot = http.get(f"/api/admin/pilots/{pilot['pilot_id']}").json()
        assert pilot["status"] == "done", pilot
        assert pilot["participants_done"] == 2
        assert pilot["results"]["kb_gap_mean"]["n_subjects"] == 2
        assert set(pilot["results"]["interruptions"]["effects"]) == {"planner", "layout", "planner:layout"}
        report = http.get(f"/api/admin/pilots/{pilot['pilot_id']}/report.html")
        assert report.status_code == 200 and "data:image/png;base64," in report.text
        # The pilot played on its own server: the study itself has no participants.
        assert http.get("/api/admin/studies/quick/participants").json() == []
        assert http.get("/api/admin/pilots/pl_nothing").status_code == 404
        with server.client() as anonymous:
            assert anonymous.post("/api/admin/studies/quick/pilots", json={"n": 2}).status_code == 401
