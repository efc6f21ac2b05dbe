"""`steakhouse analyze` in a subprocess: the docs/architecture.md JSON contract, refusals, reports."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from tests.analysis.helpers import run_cli, run_cli_json, trials_frame

EFFECT_KEYS = {"df1", "df2", "F", "p", "p_gg", "eps_gg", "np2"}
ARGS = ("--dv", "kb_gap_mean", "--dv", "interruptions", "--within", "planner", "layout")


@pytest.fixture
def trials_csv(tmp_path: Path) -> Path:
    path = tmp_path / "trials.csv"
    trials_frame(n_subjects=8).to_csv(path, index=False)
    return path


def test_json_contract(trials_csv: Path) -> None:
    out = run_cli_json("analyze", trials_csv, *ARGS)
    assert list(out) == ["kb_gap_mean", "interruptions"]
    for dv, result in out.items():
        assert result["n_subjects"] == 8, dv
        assert list(result["effects"]) == ["planner", "layout", "planner:layout"]
        for effect in result["effects"].values():
            assert set(effect) >= EFFECT_KEYS
            assert effect["df1"] == 1 and effect["df2"] == 7
            assert effect["eps_gg"] == 1.0  # two levels per factor: sphericity holds trivially
        assert [(s["by_level"], s["levels"]) for s in result["simple_effects"]] == [
            ("island_1", ["baseline", "fov_aware"]),
            ("u_shaped_1", ["baseline", "fov_aware"]),
        ]
    # The simulated data has a real planner effect on KB gap; the CLI must find it.
    assert out["kb_gap_mean"]["effects"]["planner"]["p"] < 0.001


def test_subject_defaults_to_participant_id_and_can_be_renamed(trials_csv: Path, tmp_path: Path) -> None:
    renamed = tmp_path / "renamed.csv"
    renamed.write_text(trials_csv.read_text().replace("participant_id", "who", 1))
    default = run_cli_json("analyze", trials_csv, *ARGS)
    other = run_cli_json("analyze", renamed, *ARGS, "--subject", "who")
    assert default == other
    proc = run_cli("analyze", renamed, *ARGS)
    assert proc.returncode == 1
    assert "'participant_id' not in the data" in proc.stderr


def test_missing_cell_is_refused_naming_the_subjects(trials_csv: Path, tmp_path: Path) -> None:
    lines = trials_csv.read_text().splitlines()
    # Drop P003's and P006's first main trial (baseline on island_1).
    kept = [line for line in lines if not (line.startswith(("P003,1,", "P006,1,")))]
    assert len(kept) == len(lines) - 2
    holes = tmp_path / "holes.csv"
    holes.write_text("\n".join(kept) + "\n")

    proc = run_cli("analyze", holes, *ARGS, "--json")
    assert proc.returncode == 1
    assert proc.stdout == ""
    assert "2 of 8 subjects miss at least one planner × layout cell" in proc.stderr
    assert "P003 [planner=baseline, layout=island_1 (no row)]" in proc.stderr
    assert "P006 [planner=baseline, layout=island_1 (no row)]" in proc.stderr

    out = run_cli_json("analyze", holes, *ARGS, "--drop-incomplete")
    for result in out.values():
        assert result["n_subjects"] == 6
        assert [d["subject"] for d in result["dropped_subjects"]] == ["P003", "P006"]
        assert any("n used = 6" in note for note in result["notes"])


def test_an_empty_dv_cell_is_a_missing_cell(tmp_path: Path) -> None:
    data = trials_frame(n_subjects=5)
    data.loc[7, "kb_gap_mean"] = np.nan  # written as an empty field
    path = tmp_path / "nan.csv"
    data.to_csv(path, index=False)
    assert ",," in path.read_text()
    proc = run_cli("analyze", path, "--dv", "kb_gap_mean", "--within", "planner", "layout")
    assert proc.returncode == 1
    assert "P002 [planner=baseline, layout=u_shaped_1 (NaN)]" in proc.stderr
    out = run_cli_json(
        "analyze",
        path,
        "--dv",
        "kb_gap_mean",
        "--within",
        "planner",
        "layout",
        "--drop-incomplete",
    )
    assert out["kb_gap_mean"]["n_subjects"] == 4
    # The other DV is complete, so its analysis keeps everyone.
    both = run_cli_json("analyze", path, *ARGS, "--drop-incomplete")
    assert both["interruptions"]["n_subjects"] == 5


def test_averaging_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "repeated.csv"
    trials_frame(n_subjects=4, repeats=3).to_csv(path, index=False)
    proc = run_cli("analyze", path, *ARGS, "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)["kb_gap_mean"]
    assert result["averaged"] is True and result["max_rows_per_cell"] == 3
    assert "Repeated rows averaged: 48 rows became 16 subject × cell means" in proc.stderr
    text = run_cli("analyze", path, *ARGS)
    assert "Repeated rows averaged" in text.stdout


def test_practice_rows_excluded_by_default(trials_csv: Path) -> None:
    default = run_cli_json("analyze", trials_csv, *ARGS)["kb_gap_mean"]
    kept = run_cli_json("analyze", trials_csv, *ARGS, "--include-practice")["kb_gap_mean"]
    assert "Practice rows excluded: 8 of 40 rows." in default["notes"]
    assert not default["averaged"] and kept["averaged"]
    # The practice trials score 99: included, they inflate the fov_aware × island_1 cell.
    cell = {tuple(c["levels"].values()): c["mean"] for c in kept["descriptives"]}
    assert cell[("fov_aware", "island_1")] > 40


def test_plain_text_output_is_a_readable_table(trials_csv: Path) -> None:
    proc = run_cli("analyze", trials_csv, *ARGS)
    assert proc.returncode == 0, proc.stderr
    assert "| planner × layout | 1 | 7 |" in proc.stdout
    assert "### Simple main effects of planner within layout" in proc.stdout


def test_report_writes_markdown_html_and_real_pngs(trials_csv: Path, tmp_path: Path) -> None:
    report = tmp_path / "report"
    proc = run_cli("analyze", trials_csv, *ARGS, "--report", report)
    assert proc.returncode == 0, proc.stderr
    markdown = (report / "report.md").read_text(encoding="utf-8")
    page = (report / "report.html").read_text(encoding="utf-8")
    for name in ("kb_gap_mean", "interruptions"):
        png = report / f"{name}_interaction.png"
        image = matplotlib.image.imread(png)
        assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 300
        assert image[..., :3].std() > 0.05  # something was drawn, not a blank canvas
        assert f"]({png.name})" in markdown
        assert f'src="{png.name}"' in page
        assert f"<h2>{name}</h2>" in page
    assert "Repeated-measures ANOVA" in markdown and "<table>" in page
    assert "Simple main effects of planner within layout" in page


def test_json_stays_valid_when_statistics_are_undefined(tmp_path: Path) -> None:
    data = trials_frame(n_subjects=4)
    data["completed"] = "true"  # every trial completed: no variance at all
    path = tmp_path / "flat.csv"
    data.to_csv(path, index=False)
    proc = run_cli("analyze", path, "--dv", "completed", "--within", "planner", "layout", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)["completed"]  # strict JSON: no NaN tokens
    assert "NaN" not in proc.stdout
    assert result["effects"]["planner"]["F"] is None
    assert any("F and p undefined" in note for note in result["notes"])


def test_bad_input_exits_1_with_a_reason(tmp_path: Path, trials_csv: Path) -> None:
    missing = run_cli("analyze", tmp_path / "nope.csv", *ARGS)
    assert missing.returncode == 1 and "cannot read" in missing.stderr
    unknown = run_cli("analyze", trials_csv, "--dv", "speed", "--within", "planner", "layout")
    assert unknown.returncode == 1 and "'speed' not in the data" in unknown.stderr
    same = run_cli("analyze", trials_csv, "--dv", "kb_gap_mean", "--within", "planner", "planner")
    assert same.returncode == 2 and "distinct" in same.stderr


def test_one_level_factor_is_left_out_with_a_note(trials_csv: Path, tmp_path: Path) -> None:
    """The demo study fixes the planner (one level): `analyze --within planner layout` on its
    export analyses layout alone and says why, instead of refusing."""
    import pandas as pd

    frame = pd.read_csv(trials_csv)
    one_planner = tmp_path / "demo_like.csv"
    frame[frame["planner"] == "fov_aware"].to_csv(one_planner, index=False)
    out = run_cli_json("analyze", one_planner, *ARGS)
    for result in out.values():
        assert list(result["effects"]) == ["layout"]
        assert result["within"] == ["layout"]
        assert any("'planner' has one level ('fov_aware')" in note for note in result["notes"])
    text = run_cli("analyze", one_planner, *ARGS)
    assert text.returncode == 0, text.stderr
    # Every factor constant: nothing to test, refused with the reason.
    both = tmp_path / "one_cell.csv"
    frame[(frame["planner"] == "fov_aware") & (frame["layout"] == "island_1")].to_csv(both, index=False)
    proc = run_cli("analyze", both, *ARGS)
    assert proc.returncode == 1
    assert "has only the level" in proc.stderr
