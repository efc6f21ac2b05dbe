"""Averaging, completeness, NaN, practice rows and input errors, through the public API."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from steakhouse.analysis import (
    AnalysisInputError,
    AnalysisSpec,
    IncompleteDataError,
    analyze,
)
from steakhouse.analysis.prepare import natural_levels

from .helpers import trials_frame

SPEC = AnalysisSpec(dvs=["kb_gap_mean"], within=["planner", "layout"])


def test_repeated_rows_are_averaged_and_reported() -> None:
    data = trials_frame(repeats=2)
    result = analyze(data, SPEC)["kb_gap_mean"]
    main = data[data["practice"] == "false"]
    means = main.groupby(["participant_id", "planner", "layout"], as_index=False)["kb_gap_mean"].mean()
    by_hand = analyze(means, SPEC)["kb_gap_mean"]
    assert result.averaged and not by_hand.averaged
    assert result.max_rows_per_cell == 2 and result.rows_used == len(main)
    for name, effect in result.effects.items():
        assert pytest.approx(by_hand.effects[name].F, rel=1e-12) == effect.F
    assert any(
        note.startswith(f"Repeated rows averaged: {len(main)} rows became {len(means)}") for note in result.notes
    )


def test_practice_rows_are_excluded_unless_asked() -> None:
    data = trials_frame()
    default = analyze(data, SPEC)["kb_gap_mean"]
    without = analyze(data[data["practice"] == "false"], SPEC)["kb_gap_mean"]
    assert default.effects == without.effects
    assert "Practice rows excluded: 6 of 30 rows." in default.notes
    kept = analyze(data, SPEC.model_copy(update={"include_practice": True}))["kb_gap_mean"]
    assert kept.averaged  # the practice trial lands in (fov_aware, island_1) and is averaged
    assert kept.effects["planner"].F != default.effects["planner"].F
    assert any("kept on request (6 rows)" in n for n in kept.notes)


@pytest.mark.parametrize("true_text", ["True", "1", "yes", "t"])
def test_practice_flags_in_any_usual_spelling(true_text: str) -> None:
    data = trials_frame()
    data["practice"] = data["practice"].map({"true": true_text, "false": "0"})
    assert analyze(data, SPEC)["kb_gap_mean"].rows_used == 24


def test_unreadable_practice_flag_is_an_error() -> None:
    data = trials_frame()
    data.loc[3, "practice"] = "maybe"
    with pytest.raises(AnalysisInputError, match=r"'practice' must hold true/false.*'maybe'"):
        analyze(data, SPEC)


def test_missing_cell_is_refused_naming_the_subject_and_cell() -> None:
    data = trials_frame()
    gone = (data["participant_id"] == "P004") & (data["planner"] == "baseline") & (data["layout"] == "u_shaped_1")
    with pytest.raises(IncompleteDataError) as caught:
        analyze(data[~gone], SPEC)
    message = str(caught.value)
    assert "1 of 6 subjects" in message
    assert "P004 [planner=baseline, layout=u_shaped_1 (no row)]" in message
    assert "--drop-incomplete" in message


def test_nan_makes_the_cell_missing_even_beside_a_valid_row() -> None:
    data = trials_frame(repeats=2)
    # P002 has two rows in (fov_aware, island_1); one NaN must not be averaged away.
    target = data.index[
        (data["participant_id"] == "P002")
        & (data["planner"] == "fov_aware")
        & (data["layout"] == "island_1")
        & (data["practice"] == "false")
    ][0]
    data.loc[target, "kb_gap_mean"] = np.nan
    with pytest.raises(IncompleteDataError, match=r"P002 \[planner=fov_aware, layout=island_1 \(NaN\)\]"):
        analyze(data, SPEC)
    result = analyze(data, SPEC.model_copy(update={"drop_incomplete": True}))["kb_gap_mean"]
    assert result.n_subjects == 5
    assert [d.subject for d in result.dropped_subjects] == ["P002"]
    assert result.dropped_subjects[0].missing_cells[0].reason == "NaN"
    assert any("n used = 5" in n for n in result.notes)
    assert any("1 row(s) had no value" in n for n in result.notes)


def test_other_dvs_keep_subjects_that_only_one_dv_lacks() -> None:
    data = trials_frame()
    data.loc[4, "kb_gap_mean"] = np.nan  # P001's last main trial (row 0 is its practice)
    spec = AnalysisSpec(dvs=["kb_gap_mean", "interruptions"], within=["planner", "layout"], drop_incomplete=True)
    results = analyze(data, spec)
    assert results["kb_gap_mean"].n_subjects == 5
    assert results["interruptions"].n_subjects == 6


def test_every_incomplete_dv_is_named_in_one_refusal() -> None:
    data = trials_frame()
    data.loc[4, "kb_gap_mean"] = np.nan  # P001, main trial
    data.loc[9, "interruptions"] = np.nan  # P002, main trial
    spec = AnalysisSpec(dvs=["kb_gap_mean", "interruptions"], within=["planner", "layout"])
    with pytest.raises(IncompleteDataError) as caught:
        analyze(data, spec)
    assert [e.dv for e in caught.value.errors] == ["kb_gap_mean", "interruptions"]


def test_too_few_complete_subjects() -> None:
    data = trials_frame(n_subjects=2)
    data.loc[2, "kb_gap_mean"] = np.nan
    with pytest.raises(AnalysisInputError, match="only 1 of 2 subjects"):
        analyze(data, SPEC.model_copy(update={"drop_incomplete": True}))


def test_unknown_columns_are_named_with_what_exists() -> None:
    with pytest.raises(AnalysisInputError, match=r"'kb_gap' not in the data; available: .*kb_gap_mean"):
        analyze(trials_frame(), AnalysisSpec(dvs=["kb_gap"], within=["planner", "layout"]))


def test_text_in_a_dv_is_an_error_but_booleans_are_proportions() -> None:
    data = trials_frame()
    data["kb_gap_mean"] = data["kb_gap_mean"].astype(object)
    data.loc[4, "kb_gap_mean"] = "lots"
    with pytest.raises(AnalysisInputError, match="'kb_gap_mean' must be numeric; found 'lots'"):
        analyze(data, SPEC)
    data = trials_frame()
    data["completed"] = np.where(data.index % 3 == 0, "true", "false")
    result = analyze(data, AnalysisSpec(dvs=["completed"], within=["planner", "layout"]))
    assert {c.mean for c in result["completed"].descriptives} <= {0.0, 1.0 / 6, 2 / 6, 0.5, 1.0}


def test_a_single_level_factor_is_left_out_with_a_note() -> None:
    data = trials_frame()
    data = data[data["layout"] == "island_1"]
    result = analyze(data, SPEC)
    for dv in SPEC.dvs:
        assert list(result[dv].effects) == ["planner"]
        assert any("'layout' has one level ('island_1')" in note for note in result[dv].notes)


def test_no_varying_factor_is_refused() -> None:
    data = trials_frame()
    data = data[(data["layout"] == "island_1") & (data["planner"] == "fov_aware")]
    with pytest.raises(AnalysisInputError, match="'planner' has only the level"):
        analyze(data, SPEC)


def test_a_row_without_a_subject_is_refused() -> None:
    data = trials_frame()
    data.loc[7, "participant_id"] = None
    with pytest.raises(AnalysisInputError, match="'participant_id' has an empty value"):
        analyze(data, SPEC)


def test_levels_sort_numerically_when_they_are_numbers() -> None:
    assert natural_levels(pd.Series(["10", "4", "0", "4"])) == ["0", "4", "10"]
    assert natural_levels(pd.Series(["u_shaped", "island"])) == ["island", "u_shaped"]


def test_simple_effects_average_further_factors_within_subject() -> None:
    rng = np.random.default_rng(3)
    rows = [
        {"participant_id": f"s{s}", "a": a, "b": b, "c": c, "y": rng.normal() + (a == "x") * b}
        for s in range(7)
        for a in ("x", "y")
        for b in (0, 1, 2)
        for c in ("k", "l")
    ]
    data = pd.DataFrame(rows)
    result = analyze(data, AnalysisSpec(dvs=["y"], within=["a", "b", "c"]))["y"]
    assert len(result.effects) == 7
    assert [(s.by_level, s.levels) for s in result.simple_effects] == [
        ("0", ("x", "y")),
        ("1", ("x", "y")),
        ("2", ("x", "y")),
    ]
    means = data.groupby(["participant_id", "a", "b"])["y"].mean().unstack(["a", "b"])
    for effect in result.simple_effects:
        b = int(effect.by_level)
        expected = stats.ttest_rel(means[("x", b)], means[("y", b)])
        assert effect.t == pytest.approx(expected.statistic, rel=1e-12)
        assert effect.p == pytest.approx(expected.pvalue, rel=1e-12)
    holm = sorted(s.p_holm for s in result.simple_effects)
    raw = sorted(s.p for s in result.simple_effects)
    assert holm[0] == pytest.approx(min(1.0, 3 * raw[0]))


def test_a_dv_without_any_variance_gives_undefined_statistics_not_numbers() -> None:
    data = trials_frame()
    data["flat"] = 1.0
    result = analyze(data, AnalysisSpec(dvs=["flat"], within=["planner", "layout"]))["flat"]
    for effect in result.effects.values():
        assert effect.F is None and effect.p is None and effect.np2 is None
    assert all(s.t is None and s.p_holm is None for s in result.simple_effects)


def test_excluded_participants_are_left_out_unless_asked() -> None:
    data = trials_frame()
    data["participant_excluded"] = np.where(data["participant_id"] == "P002", "true", "false")
    data.loc[data["participant_id"] == "P002", "kb_gap_mean"] = np.nan  # would be refused
    result = analyze(data, SPEC)["kb_gap_mean"]
    assert result.n_subjects == 5
    assert "Rows of excluded participants left out: 4." in result.notes  # after practice
    with pytest.raises(IncompleteDataError, match="P002"):
        analyze(data, SPEC.model_copy(update={"include_excluded": True}))
