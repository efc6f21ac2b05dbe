"""Further reference cases: datasets shipped inside PyPI packages, with the values their
documentation or test suites publish (each compared to the digits published).

- pingouin 0.7.0 `rm_anova2` (2 × 3 within, n = 10): values asserted in pingouin's own test
  suite, github.com/raphaelvallat/pingouin `tests/test_parametric.py::test_rm_anova2`
  ("Compare with JAMOVI"; read at commit 3cfb649): MS, F, ng2, n2, np2, eps.
- pingouin 0.7.0 `rm_anova_wide` (one factor, 4 levels, 12 subjects of whom 3 have NaN): the
  `pingouin.rm_anova` docstring, Example 1 (pingouin-stats.org/build/html/generated/
  pingouin.rm_anova.html, v0.7.0): F 5.200652, p 0.006557, ng2 0.346392, eps 0.694329 on
  ddof 3/24; the same test file's `test_rm_anova` adds np2 0.39397 and p-GG-corr 0.01670
  (JAMOVI). pingouin drops
  subjects with a NaN listwise, which is our --drop-incomplete.
- statsmodels 0.15.0 `anova-rm-test-data.csv` (2 × 3 × 2 within, n = 8): R `ez::ezANOVA`
  values asserted in statsmodels' `stats/tests/test_anova_rm.py` for one, two and three factors.
"""

from __future__ import annotations

import pandas as pd
import pingouin as pg
import pytest
from steakhouse.analysis import AnalysisSpec, analyze

from .helpers import DATA, assert_published


def test_pingouin_rm_anova2_jamovi_values() -> None:
    data = pg.read_dataset("rm_anova2")
    spec = AnalysisSpec(dvs=["Performance"], within=["Time", "Metric"], subject="Subject")
    effects = analyze(data, spec)["Performance"].effects
    names = ["Time", "Metric", "Time:Metric"]
    published = {
        "MS": ["828.81667", "682.61667", "112.21667"],
        "F": ["33.85228", "26.95919", "12.63227"],
        "ng2": ["0.25401", "0.35933", "0.08442"],
        "np2": ["0.78998", "0.74972", "0.58395"],
        "eps": ["1.0", "0.96910", "0.72717"],
    }
    for i, name in enumerate(names):
        e = effects[name]
        assert_published(e.SS / e.df1, published["MS"][i], f"{name} MS")
        assert_published(e.F, published["F"][i], f"{name} F")
        assert_published(e.ng2, published["ng2"][i], f"{name} ng2")
        assert_published(e.np2, published["np2"][i], f"{name} np2")
        assert_published(e.eps_gg, published["eps"][i], f"{name} eps")
    # n2 = SS / SS_total (published 0.17080, 0.28134, 0.04625): SS_total from the raw data.
    total = ((data["Performance"] - data["Performance"].mean()) ** 2).sum()
    for name, n2 in zip(names, ["0.17080", "0.28134", "0.04625"], strict=True):
        assert_published(effects[name].SS / total, n2, f"{name} n2")
    assert [(effects[n].df1, effects[n].df2) for n in names] == [(1, 9), (2, 18), (2, 18)]


def rm_anova_wide_long() -> pd.DataFrame:
    wide = pg.read_dataset("rm_anova_wide")
    wide["subject"] = [f"s{i:02d}" for i in range(len(wide))]
    return wide.melt(id_vars="subject", var_name="time", value_name="score")


def test_pingouin_rm_anova_wide_docstring_values() -> None:
    spec = AnalysisSpec(dvs=["score"], within=["time"], subject="subject", drop_incomplete=True)
    result = analyze(rm_anova_wide_long(), spec)["score"]
    effect = result.effects["time"]
    assert (effect.df1, effect.df2) == (3, 24)
    assert result.n_subjects == 9
    assert sorted(d.subject for d in result.dropped_subjects) == ["s02", "s06", "s10"]
    assert_published(effect.F, "5.200652", "F")
    assert_published(effect.p, "0.006557", "p")
    assert_published(effect.ng2, "0.346392", "ng2")
    assert_published(effect.eps_gg, "0.694329", "eps")
    assert_published(effect.np2, "0.39397", "np2")
    assert_published(effect.p_gg, "0.01670", "p_GG")
    assert result.simple_effects == []


@pytest.fixture(scope="module")
def statsmodels_data() -> pd.DataFrame:
    return pd.read_csv(DATA / "statsmodels_anova_rm_test_data.csv", index_col=0)


@pytest.mark.parametrize(
    ("rows", "within", "published"),
    [
        (16, ["B"], {"B": (1, 7, "22.4", "0.002125452")}),
        (
            48,
            ["A", "B"],
            {
                "A": (1, 7, "40.14159", "3.905263e-04"),
                "B": (2, 14, "29.21739", "1.007549e-05"),
                "A:B": (2, 14, "17.10545", "1.741322e-04"),
            },
        ),
        (
            None,
            ["A", "B", "D"],
            {
                "A": (1, 7, "8.7650709", "0.021087505"),
                "B": (2, 14, "8.4985785", "0.003833921"),
                "D": (1, 7, "20.5076546", "0.002704428"),
                "A:B": (2, 14, "0.8457797", "0.450021759"),
                "A:D": (1, 7, "21.7593382", "0.002301792"),
                "B:D": (2, 14, "6.2416695", "0.011536846"),
                "A:B:D": (2, 14, "5.4253359", "0.018010647"),
            },
        ),
    ],
    ids=["one-way", "two-way", "three-way"],
)
def test_statsmodels_ezanova_values(
    statsmodels_data: pd.DataFrame, rows: int | None, within: list[str], published: dict
) -> None:
    # The first 16 rows are B levels a/b of one A and D level: the one-way case of the upstream
    # test (which drops D and A by slicing, exactly as here).
    data = statsmodels_data if rows is None else statsmodels_data.iloc[:rows]
    spec = AnalysisSpec(dvs=["DV"], within=within, subject="id")
    effects = analyze(data, spec)["DV"].effects
    assert list(effects) == list(published)
    for name, (df1, df2, f_text, p_text) in published.items():
        assert (effects[name].df1, effects[name].df2) == (df1, df2)
        assert_published(effects[name].F, f_text, f"{name} F")
        assert_published(effects[name].p, p_text, f"{name} p")
