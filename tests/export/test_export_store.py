"""`steakhouse export` on a study written through the store, on SQLite and PostgreSQL."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest
from steakhouse.server.game.metrics import trial_metrics
from steakhouse.server.services.exports import export_context
from steakhouse.store import studies as study_store
from steakhouse.store.db import Database
from steakhouse.store.export import FORMULA_STARTS, TABLES, format_cell
from steakhouse.store.export_columns import METRIC_COLUMNS, Column

from tests.utils.factories import HOSTILE, SLUG, UNICODE_TEXT, SeededStudy, add_events, seed_study

TRIALS_FIXED_HEADER = [
    "study",
    "participant_id",
    "external_key",
    "ext_PROLIFIC_PID",
    "ext_SESSION_ID",
    "ext_STUDY_ID",
    "order_index",
    "participant_status",
    "participant_excluded",
    "trial_id",
    "position",
    "practice",
    "planner",
    "layout",
    "seed",
    "status",
    "started_at",
    "ended_at",
    "duration_s",
    "completed",
    "end_reason",
    "timesteps",
    "delivered",
    "orders_left",
    "interruptions",
    "interruption_rate",
    "redundant_actions",
    "actions",
    "human_actions",
    "robot_actions",
    "subtask_picks",
    "subtask_changes",
    "kb_gap_mean",
    "kb_gap_max",
    "robot_in_fov_ticks",
    "robot_in_fov_fraction",
    "planner_ms_p50",
    "planner_ms_p95",
    "deadline_misses",
    "lateness_ms_p50",
    "lateness_ms_p99",
    "lateness_ms_max",
    "pauses",
    "paused_s",
    "q_tlx_mental",
    "q_tlx_physical",
    "q_tlx_temporal",
    "q_tlx_performance",
    "q_tlx_effort",
    "q_tlx_frustration",
    "q_comments",
    "q_tlx_raw",
    "view",
]


def export(url: str, out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "export",
            *("--study", SLUG),
            "--out",
            str(out),
            *("--database-url", url),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )


def read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(encoding="utf-8", newline="") as handle:
        reader = csv.DictReader(handle)
        return list(reader.fieldnames or []), list(reader)


def columns_of(url: str) -> dict[str, list[Column]]:
    db = Database(url)
    try:
        with db.session() as session:
            study = study_store.get_study(session, slug=SLUG)
            assert study is not None
            context = export_context(session, study)
            return {t.filename: t.columns(context) for t in TABLES.values()}
    finally:
        db.dispose()


@pytest.fixture
def exported(migrated_url: str, tmp_path: Path) -> tuple[SeededStudy, Path, str]:
    seeded = seed_study(migrated_url)
    out = tmp_path / "export"
    proc = export(migrated_url, out)
    assert proc.returncode == 0, proc.stderr
    assert f"{out / 'events.csv'}: {seeded.n_events} rows" in proc.stdout
    return seeded, out, migrated_url


def test_files_headers_and_row_counts(exported: tuple[SeededStudy, Path, str]) -> None:
    seeded, out, url = exported
    assert sorted(p.name for p in out.iterdir()) == [
        "codebook.md",
        "events.csv",
        "participants.csv",
        "questionnaires.csv",
        "trials.csv",
    ]
    header, trials = read(out / "trials.csv")
    assert header == TRIALS_FIXED_HEADER  # stable order: new columns only ever appended
    assert len(trials) == 4 * 5
    specs = columns_of(url)
    for name in ("events.csv", "questionnaires.csv", "participants.csv"):
        assert read(out / name)[0] == [c.name for c in specs[name]], name
    _, events = read(out / "events.csv")
    assert len(events) == seeded.n_events
    _, answers = read(out / "questionnaires.csv")
    assert len(answers) == 15 * 6 + 4  # 6 TLX items per answered main trial + P0's comments
    _, participants = read(out / "participants.csv")
    assert [p["participant_id"] for p in participants] == seeded.participants


def test_metrics_are_recomputable_from_events_csv_alone(
    exported: tuple[SeededStudy, Path, str],
) -> None:
    _, out, _ = exported
    by_trial: dict[str, list[dict[str, str]]] = defaultdict(list)
    for row in read(out / "events.csv")[1]:
        by_trial[row["trial_id"]].append(row)
    _, trials = read(out / "trials.csv")
    checked = 0
    for trial in trials:
        if trial["status"] != "done":
            assert trial["trial_id"] not in by_trial
            assert all(trial[c.name] == "" for c in METRIC_COLUMNS)
            continue
        recomputed = trial_metrics(by_trial[trial["trial_id"]])
        for column in METRIC_COLUMNS:
            assert trial[column.name] == format_cell(column, recomputed[column.name]), (
                trial["trial_id"],
                column.name,
            )
        checked += 1
    assert checked == 19
    # The pause at tick 3 survives the trip through a JSON cell.
    assert {t["pauses"] for t in trials if t["status"] == "done"} == {"1"}


def test_formula_text_is_neutralised_everywhere_and_numbers_are_not(
    exported: tuple[SeededStudy, Path, str],
) -> None:
    _, out, url = exported
    specs = columns_of(url)
    for name, columns in specs.items():
        _, rows = read(out / name)
        text_columns = [c.name for c in columns if c.kind in ("text", "json")]
        for row in rows:
            for column in text_columns:
                assert not row[column].startswith(FORMULA_STARTS), (name, column, row[column])

    _, participants = read(out / "participants.csv")
    hostile = participants[0]
    assert hostile["ext_PROLIFIC_PID"] == "'" + HOSTILE[0]
    assert hostile["ext_STUDY_ID"] == "'" + HOSTILE[1]
    assert hostile["ext_SESSION_ID"] == "'" + HOSTILE[2]
    assert hostile["external_key"] == "PROLIFIC_PID:" + HOSTILE[0]  # not at the start: safe
    assert participants[1]["exclusion_reason"] == "'" + HOSTILE[4]
    assert participants[1]["status"] == "excluded" and participants[1]["excluded"] == "true"

    _, answers = read(out / "questionnaires.csv")
    comments = [a["value_text"] for a in answers if a["item_id"] == "comments"]
    assert comments == ["'" + HOSTILE[3], UNICODE_TEXT, UNICODE_TEXT, UNICODE_TEXT]
    _, events = read(out / "events.csv")
    assert {e["human_facing_y"] for e in events} == {"-1"}  # a number keeps its sign
    assert events[0]["extra"] == '{"future_field":{"x":-1}}'  # unknown payload keys are kept


def test_trials_csv_is_what_the_analysis_needs(exported: tuple[SeededStudy, Path, str]) -> None:
    seeded, out, _ = exported
    _, trials = read(out / "trials.csv")
    main = [t for t in trials if t["practice"] == "false"]
    assert {(t["planner"], t["layout"]) for t in main} == {
        ("greedy", "island_1"),
        ("greedy", "u_shaped_1"),
        ("fov_aware", "island_1"),
        ("fov_aware", "u_shaped_1"),
    }
    done = [t for t in main if t["status"] == "done"]
    for trial in done:
        tlx = [
            float(trial[f"q_tlx_{k}"])
            for k in ("mental", "physical", "temporal", "performance", "effort", "frustration")
        ]
        assert float(trial["q_tlx_raw"]) == pytest.approx(sum(tlx) / 6)
        assert float(trial["duration_s"]) >= 0
    pending = [t for t in trials if t["status"] == "pending"]
    assert [t["participant_id"] for t in pending] == [seeded.participants[-1]]
    assert pending[0]["q_tlx_raw"] == "" and pending[0]["timesteps"] == ""


def test_codebook_describes_every_column_of_every_file(
    exported: tuple[SeededStudy, Path, str],
) -> None:
    _, out, _ = exported
    codebook = (out / "codebook.md").read_text(encoding="utf-8")
    sections = re.split(r"^## ", codebook, flags=re.MULTILINE)
    for name in ("trials.csv", "events.csv", "questionnaires.csv", "participants.csv"):
        (section,) = [s for s in sections if s.startswith(name)]
        documented = re.findall(r"^\| `([^`]+)` \| (\S[^|]*) \|", section, flags=re.MULTILINE)
        assert [c for c, _ in documented] == read(out / name)[0], name
        assert all(kind.strip() for _, kind in documented)
        assert section.startswith(f"{name} ("), "row count in the heading"
    assert "| `comments` | Anything else? | free text |" in codebook
    assert "0–100 in steps of 5 (Very low … Very high)" in codebook
    assert "apostrophe" in codebook


def test_unknown_study_and_missing_database(migrated_url: str, tmp_path: Path) -> None:
    seed_study(migrated_url, n_participants=2)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "export",
            "nope",
            "--out",
            str(tmp_path / "o"),
            "--database-url",
            migrated_url,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1 and "no study 'nope' (studies: exptest)" in proc.stderr
    missing = tmp_path / "absent" / "steakhouse.db"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "export",
            SLUG,
            "--out",
            str(tmp_path / "o"),
            "--database-url",
            f"sqlite:///{missing}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1 and "no database at" in proc.stderr
    assert not missing.exists()


RSS_PROBE = """
import resource, sys
from steakhouse.cli.main import main
code = main(sys.argv[1:])
print("maxrss_kb", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
sys.exit(code)
"""


def _export_peak_rss_mb(url: str, out: Path) -> float:
    proc = subprocess.run(
        [sys.executable, "-c", RSS_PROBE, "export", "--study", SLUG, "--out", str(out), "--database-url", url],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    (line,) = [x for x in proc.stdout.splitlines() if x.startswith("maxrss_kb")]
    return int(line.split()[1]) / 1024


def test_events_export_memory_does_not_grow_with_the_number_of_events(
    migrated_url: str,
    tmp_path: Path,
) -> None:
    seeded = seed_study(migrated_url, n_participants=1, ticks=10, unfinished_last=False)
    trial = next(iter(seeded.trials))
    add_events(migrated_url, trial, start=10, count=4_000)
    small = _export_peak_rss_mb(migrated_url, tmp_path / "small")
    add_events(migrated_url, trial, start=4_010, count=36_000)
    large = _export_peak_rss_mb(migrated_url, tmp_path / "large")
    rows = sum(1 for _ in (tmp_path / "large" / "events.csv").open(encoding="utf-8")) - 1
    assert rows == 5 * 10 + 40_000  # practice + 4 conditions of 10 ticks, plus the added ones
    # 36,000 more events (≈2 kB each as Python objects) would add > 70 MB if they were held.
    assert large - small < 25, f"peak RSS {small:.0f} MB → {large:.0f} MB"


def test_exported_trials_round_trip_through_analyze(
    exported: tuple[SeededStudy, Path, str],
) -> None:
    seeded, out, _ = exported
    args = [
        sys.executable,
        "-m",
        "steakhouse.cli.main",
        "analyze",
        str(out / "trials.csv"),
        "--dv",
        "kb_gap_mean",
        "--dv",
        "q_tlx_raw",
        "--within",
        "planner",
        "layout",
    ]
    refused = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 1
    # The participant with a pending trial is named; the excluded one is not even considered.
    assert f"{seeded.participants[-1]} [planner=fov_aware, layout=u_shaped_1 (NaN)]" in refused.stderr
    assert seeded.participants[1] not in refused.stderr
    proc = subprocess.run([*args, "--drop-incomplete", "--json"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert {dv: r["n_subjects"] for dv, r in result.items()} == {"kb_gap_mean": 2, "q_tlx_raw": 2}
    assert "Rows of excluded participants left out: 4." in result["kb_gap_mean"]["notes"]
