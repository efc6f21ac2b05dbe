"""Issue 7's done criterion, end to end: scripted participants play a 2 × 2 study on a real
server (PostgreSQL and SQLite); the admin routes stream the same files as `steakhouse export`;
the metrics recompute from events.csv; trials.csv goes through `steakhouse analyze` and gives
what the dashboard's analysis route gives."""

from __future__ import annotations

import asyncio
import csv
import io
import json
import subprocess
import sys
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from steakhouse.bots.swarm import run_bots
from steakhouse.server.game.metrics import trial_metrics
from steakhouse.store.export import format_cell
from steakhouse.store.export_columns import METRIC_COLUMNS

from tests.utils.db import fresh_database
from tests.utils.server import LiveServer, live_server

LIVE_TOML = """
slug = "livexp"
title = "live export test"
consent = "ok"
instructions = "ok"
horizon = 90
disconnect_grace_s = 5

[practice]
layout = "practice"
horizon = 40

[factors]
planner = ["greedy", "fov_aware"]
layout = ["island_1", "u_shaped_1"]

[questionnaire]
preset = "none"

[[questionnaire.items]]
id = "fun"
prompt = "Fun?"
min = 1
max = 5

[[questionnaire.items]]
id = "note"
prompt = "Notes"
kind = "text"
required = true

[completion]
code = "LIVEXP-OK"
"""
N_BOTS = 4
HOSTILE_PID = '=HYPERLINK("http://evil","click")'
ANALYZE = ("--dv", "kb_gap_mean", "--dv", "interruptions", "--within", "planner", "layout")


@dataclass
class Played:
    server: LiveServer
    out: Path  # `steakhouse export` of the same database
    hostile_participant: str


def cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module", params=["postgres", "sqlite"])
def played(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Played]:
    studies = tmp_path_factory.mktemp("studies")
    (studies / "livexp.toml").write_text(LIVE_TOML, encoding="utf-8")
    pg = request.getfixturevalue("pg_url") if request.param == "postgres" else None
    with (
        fresh_database(request.param, tmp_path_factory.mktemp("db"), pg) as url,
        live_server(url, studies_dir=studies, tick_hz=40) as server,
    ):
        reports = asyncio.run(run_bots(server.base_url, "livexp", N_BOTS, seed=5, prefix="lx"))
        assert all(r.ok for r in reports), [r.error for r in reports]
        with server.client() as http:  # enrols, never plays: pending trials, hostile id
            entry = http.post(
                "/api/studies/livexp/participants",
                json={"external_ids": {"PROLIFIC_PID": HOSTILE_PID}},
            )
            assert entry.status_code == 201, entry.text
        out = tmp_path_factory.mktemp("export")
        proc = cli("export", "livexp", "--out", out, "--database-url", url)
        assert proc.returncode == 0, proc.stderr
        yield Played(server, out, entry.json()["participant_id"])


def rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


def test_routes_need_the_admin_token_and_a_real_study(played: Played) -> None:
    with played.server.client() as http:
        base = "/api/admin/studies/livexp"
        assert http.get(f"{base}/export/trials.csv").status_code == 401
        assert http.get(f"{base}/analysis").status_code == 401
        headers = played.server.admin_headers
        assert http.get("/api/admin/studies/nope/export/trials.csv", headers=headers).status_code == 404
        missing = http.get(f"{base}/export/secrets.csv", headers=headers)
        assert missing.status_code == 404 and "one of trials, events" in missing.json()["detail"]


@pytest.mark.parametrize("name", ["trials", "events", "questionnaires", "participants"])
def test_http_downloads_equal_the_cli_export(played: Played, name: str) -> None:
    with played.server.client() as http:
        response = http.get(f"/api/admin/studies/livexp/export/{name}.csv", headers=played.server.admin_headers)
    assert response.status_code == 200
    assert response.headers["content-type"] == "text/csv; charset=utf-8"
    assert response.headers["cache-control"] == "no-store"
    assert f'filename="livexp-{name}.csv"' in response.headers["content-disposition"]
    assert response.content == (played.out / f"{name}.csv").read_bytes()


def test_codebook_route_documents_the_downloaded_columns(played: Played) -> None:
    with played.server.client() as http:
        response = http.get("/api/admin/studies/livexp/export/codebook.md", headers=played.server.admin_headers)
    assert response.status_code == 200 and response.headers["content-type"].startswith("text/markdown")
    for name in ("trials", "events", "questionnaires", "participants"):
        header = (played.out / f"{name}.csv").read_text(encoding="utf-8").splitlines()[0]
        for column in header.split(","):
            assert f"| `{column}` |" in response.text, (name, column)


def test_game_loop_metrics_recompute_from_events_csv(played: Played) -> None:
    events: dict[str, list[dict[str, str]]] = defaultdict(list)
    for row in rows((played.out / "events.csv").read_text(encoding="utf-8")):
        events[row["trial_id"]].append(row)
    trials = rows((played.out / "trials.csv").read_text(encoding="utf-8"))
    done = [t for t in trials if t["status"] == "done"]
    assert len(done) == N_BOTS * 5
    for trial in done:
        recomputed = trial_metrics(events[trial["trial_id"]])
        for column in METRIC_COLUMNS:
            assert trial[column.name] == format_cell(column, recomputed[column.name]), (
                trial["trial_id"],
                column.name,
            )
        assert int(trial["timesteps"]) == len(events[trial["trial_id"]]) > 0
    answers = rows((played.out / "questionnaires.csv").read_text(encoding="utf-8"))
    assert len(answers) == N_BOTS * 4 * 2  # two items after each main trial


def test_hostile_recruitment_id_is_neutralised(played: Played) -> None:
    participants = rows((played.out / "participants.csv").read_text(encoding="utf-8"))
    (hostile,) = [p for p in participants if p["participant_id"] == played.hostile_participant]
    assert hostile["ext_PROLIFIC_PID"] == "'" + HOSTILE_PID
    assert hostile["status"] == "consent_pending"


def test_trials_csv_round_trips_through_analyze_and_matches_the_dashboard(
    played: Played,
    tmp_path: Path,
) -> None:
    trials_csv = played.out / "trials.csv"
    refused = cli("analyze", trials_csv, *ANALYZE)
    # The enrolled-but-idle participant has no measured cell: refused, by name.
    assert refused.returncode == 1
    assert played.hostile_participant in refused.stderr
    proc = cli("analyze", trials_csv, *ANALYZE, "--drop-incomplete", "--json", "--report", tmp_path / "report")
    assert proc.returncode == 0, proc.stderr
    from_csv = json.loads(proc.stdout)
    assert from_csv["kb_gap_mean"]["n_subjects"] == N_BOTS
    assert "Practice rows excluded" in " ".join(from_csv["kb_gap_mean"]["notes"])
    for name in ("report.md", "report.html", "kb_gap_mean_interaction.png", "interruptions_interaction.png"):
        assert (tmp_path / "report" / name).stat().st_size > 0

    with played.server.client() as http:
        response = http.get("/api/admin/studies/livexp/analysis", headers=played.server.admin_headers)
    assert response.status_code == 200, response.text
    dashboard = response.json()
    assert list(dashboard["results"]) == ["kb_gap_mean", "interruptions"]
    for dv in ("kb_gap_mean", "interruptions"):
        ours, theirs = from_csv[dv], dashboard["results"][dv]
        assert theirs["n_subjects"] == ours["n_subjects"]
        assert theirs["effects"] == ours["effects"]
        assert theirs["simple_effects"] == ours["simple_effects"]
        assert any("not done" in n for n in theirs["notes"])


def test_dashboard_report_and_plot(played: Played) -> None:
    headers = played.server.admin_headers
    with played.server.client() as http:
        page = http.get("/api/admin/studies/livexp/analysis/report.html", headers=headers)
        plot = http.get("/api/admin/studies/livexp/analysis/kb_gap_mean.png", headers=headers)
        bad = http.get("/api/admin/studies/livexp/analysis?dv=nonsense", headers=headers)
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert page.text.count('src="data:image/png;base64,') == 2
    assert "<h2>kb_gap_mean</h2>" in page.text
    assert plot.status_code == 200 and plot.content.startswith(b"\x89PNG\r\n\x1a\n")
    assert bad.status_code == 422 and "'nonsense' not in the data" in bad.json()["detail"][0]["msg"]
