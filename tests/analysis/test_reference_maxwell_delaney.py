"""Maxwell & Delaney Table 12.1 (2 noise × 3 angle, n = 10): every value of the expected JSON.

Each value must agree to 1e-6 both absolutely and relative to its size (the p values are as small
as 1e-7, where an absolute 1e-6 alone would check nothing).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from steakhouse.analysis import AnalysisSpec, DvAnalysis, analyze

from .helpers import run_cli_json

TOL = 1e-6
# Expected-JSON field → our field. A field missing here fails the test, so nothing is skipped.
EFFECT_FIELDS = {
    "df1": "df1",
    "df2": "df2",
    "SS": "SS",
    "SS_error": "SS_error",
    "F": "F",
    "p": "p",
    "np2": "np2",
    "ng2": "ng2",
    "eps_GG": "eps_gg",
    "p_GG": "p_gg",
}
SIMPLE_FIELDS = {
    "mean_diff": "mean_diff",
    "t": "t",
    "df": "df",
    "p": "p",
    "p_holm": "p_holm",
    "p_bonferroni": "p_bonferroni",
}


def close(actual: float | None, expected: float) -> bool:
    if actual is None:
        return False
    diff = abs(actual - expected)
    return diff <= TOL and diff <= TOL * abs(expected) + 1e-300


def md_result(md_csv: Path) -> DvAnalysis:
    spec = AnalysisSpec(dvs=["value"], within=["factorA", "factorB"], subject="subject")
    return analyze(pd.read_csv(md_csv), spec)["value"]


def effect_key(name: str) -> str:
    # The CSV's factor columns are `factorA` (noise) and `factorB` (angle).
    return {"A": "factorA", "B": "factorB", "AxB": "factorA:factorB"}[name]


def check_against(result: dict, expected: dict) -> int:
    """Compare a result (as the JSON dict) with every expected value; return how many."""
    checked = 0
    assert set(result["effects"]) == {effect_key(k) for k in expected["anova"]}
    for name, values in expected["anova"].items():
        ours = result["effects"][effect_key(name)]
        for field, value in values.items():
            assert field in EFFECT_FIELDS, f"unmapped expected field {field}"
            actual = ours[EFFECT_FIELDS[field]]
            assert close(actual, value), f"{name}.{field}: {actual!r} != {value!r}"
            checked += 1

    simple = result["simple_effects"]
    assert len(simple) == len(expected["simple_effects_A_within_B"])
    for ours, wanted in zip(simple, expected["simple_effects_A_within_B"], strict=True):
        for field, value in wanted.items():
            if field == "B_level":
                assert ours["by_level"] == value
            elif field == "A_levels":
                assert list(ours["levels"]) == value
            else:
                assert field in SIMPLE_FIELDS, f"unmapped expected field {field}"
                actual = ours[SIMPLE_FIELDS[field]]
                assert close(actual, value), f"{wanted['B_level']}.{field}: {actual!r}"
            checked += 1
    return checked


def test_every_published_value_matches(md_csv: Path, md_expected: dict) -> None:
    result = md_result(md_csv).model_dump(mode="json")
    assert result["n_subjects"] == 10
    assert check_against(result, md_expected) == 3 * 10 + 3 * 8


def test_cli_json_matches_the_same_values(md_csv: Path, md_expected: dict) -> None:
    out = run_cli_json("analyze", md_csv, "--dv", "value", "--within", "factorA", "factorB", "--subject", "subject")
    assert list(out) == ["value"]
    check_against(out["value"], md_expected)


def test_cell_means(md_csv: Path) -> None:
    # Condition means of Table 12.1 (ms), summed by hand from the CSV's ten rows per cell.
    result = md_result(md_csv)
    means = {tuple(c.levels.values()): c.mean for c in result.descriptives}
    assert means == {
        ("absent", "0"): 462.0,
        ("absent", "4"): 510.0,
        ("absent", "8"): 528.0,
        ("present", "0"): 492.0,
        ("present", "4"): 660.0,
        ("present", "8"): 762.0,
    }
    assert all(c.n == 10 for c in result.descriptives)
