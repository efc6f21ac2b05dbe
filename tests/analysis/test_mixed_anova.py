"""The mixed-design ANOVA (within × between-subject factors) against three independent
computations: pingouin's mixed_anova (one within × one between factor), the textbook split-plot
partition of sums of squares written out here, and statsmodels' OLS type III on each subject's
contrast score for unequal group sizes. With no between factor it is `rm_anova` exactly."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pingouin as pg
import pytest
import statsmodels.formula.api as smf
from hypothesis import given, settings
from hypothesis import strategies as st
from statsmodels.stats.anova import anova_lm
from steakhouse.analysis import AnalysisSpec, analyze
from steakhouse.analysis.mixed_anova import mixed_anova
from steakhouse.analysis.prepare import AnalysisInputError, cell_means, normalise
from steakhouse.analysis.rm_anova import rm_anova

REL = 1e-8


def split_plot(group_sizes: list[int], n_within: int, seed: int, effect: float = 0.8) -> pd.DataFrame:
    """Long data: subject, view (between), planner (within), y with subject offsets and noise."""
    rng = np.random.default_rng(seed)
    rows = []
    for g, size in enumerate(group_sizes):
        for s in range(size):
            offset = rng.normal(0, 1.5)
            for j in range(n_within):
                y = 10 + offset + effect * j + 0.6 * g * j + rng.normal(0, 1)
                rows.append({"subject": f"g{g}s{s}", "view": f"v{g}", "planner": f"p{j}", "y": y})
    return pd.DataFrame(rows)


def ours(frame: pd.DataFrame, within: list[str], between: list[str]) -> dict:
    spec = AnalysisSpec(dvs=["y"], within=within, between=between, subject="subject")
    return analyze(frame, spec)["y"].effects


def close(a: float | None, b: float) -> bool:
    return a is not None and math.isclose(a, b, rel_tol=REL, abs_tol=1e-10)


@settings(max_examples=25, deadline=None)
@given(
    n_per_group=st.integers(3, 7),
    n_groups=st.integers(2, 3),
    n_within=st.integers(2, 4),
    seed=st.integers(0, 10_000),
)
def test_matches_pingouin_mixed_anova_on_balanced_designs(
    n_per_group: int, n_groups: int, n_within: int, seed: int
) -> None:
    frame = split_plot([n_per_group] * n_groups, n_within, seed)
    effects = ours(frame, ["planner"], ["view"])
    table = pg.mixed_anova(data=frame, dv="y", within="planner", between="view", subject="subject", correction=True)
    rows = {r["Source"]: r for _, r in table.iterrows()}
    for name, source in (("view", "view"), ("planner", "planner"), ("planner:view", "Interaction")):
        e, row = effects[name], rows[source]
        assert (e.df1, e.df2) == (row["DF1"], row["DF2"]), name
        assert close(e.F, row["F"]), (name, e.F, row["F"])
        assert close(e.p, row["p_unc"]), name
        assert close(e.SS, row["SS"]), name
        assert close(e.np2, row["np2"]), name
    if n_within > 2:
        assert close(effects["planner"].eps_gg, rows["planner"]["eps"])


def test_the_textbook_split_plot_partition() -> None:
    """Maxwell & Delaney's split-plot sums of squares, from group and cell means directly."""
    frame = split_plot([5, 5], 3, seed=3)
    y = frame.pivot(index="subject", columns="planner", values="y")
    group = frame.groupby("subject")["view"].first().loc[y.index]
    n, c = y.shape
    grand = y.to_numpy().mean()
    subj = y.mean(axis=1)
    gmean = {g: y[group == g].to_numpy().mean() for g in group.unique()}
    cell = {g: y[group == g].mean(axis=0) for g in group.unique()}
    col = y.mean(axis=0)
    ss_a = c * sum((group == g).sum() * (gmean[g] - grand) ** 2 for g in gmean)
    ss_s_a = c * sum((subj[i] - gmean[group[i]]) ** 2 for i in y.index)
    ss_b = n * float(((col - grand) ** 2).sum())
    ss_ab = sum((group == g).sum() * float(((cell[g] - gmean[g] - col + grand) ** 2).sum()) for g in gmean)
    resid = sum(float(((y.loc[i] - subj[i] - cell[group[i]] + gmean[group[i]]) ** 2).sum()) for i in y.index)
    df_s_a, df_resid = n - 2, (n - 2) * (c - 1)
    effects = ours(frame, ["planner"], ["view"])
    assert close(effects["view"].SS, ss_a) and close(effects["view"].SS_error, ss_s_a)
    assert close(effects["view"].F, (ss_a / 1) / (ss_s_a / df_s_a))
    assert close(effects["planner"].F, (ss_b / (c - 1)) / (resid / df_resid))
    assert close(effects["planner:view"].F, (ss_ab / (c - 1)) / (resid / df_resid))
    assert close(effects["planner:view"].SS_error, resid)


def test_unequal_groups_are_type_iii_like_ols_on_the_contrast_scores() -> None:
    frame = split_plot([3, 6, 4], 2, seed=11)
    y = frame.pivot(index="subject", columns="planner", values="y")
    scores = pd.DataFrame(
        {
            "diff": (y["p0"] - y["p1"]) / math.sqrt(2),
            "total": (y["p0"] + y["p1"]) / math.sqrt(2),
            "g": frame.groupby("subject")["view"].first().loc[y.index],
        }
    )
    within = anova_lm(smf.ols("diff ~ C(g, Sum)", scores).fit(), typ=3)
    between = anova_lm(smf.ols("total ~ C(g, Sum)", scores).fit(), typ=3)
    effects = ours(frame, ["planner"], ["view"])
    assert close(effects["planner"].F, within.loc["Intercept", "F"])
    assert close(effects["planner:view"].F, within.loc["C(g, Sum)", "F"])
    assert close(effects["planner:view"].p, within.loc["C(g, Sum)", "PR(>F)"])
    assert close(effects["view"].F, between.loc["C(g, Sum)", "F"])
    assert (effects["view"].df1, effects["view"].df2) == (2.0, 10.0)


def test_without_between_factors_it_is_the_repeated_measures_anova() -> None:
    rng = np.random.default_rng(5)
    rows = [
        {"subject": f"s{s}", "a": f"a{i}", "b": f"b{j}", "y": rng.normal(i + s * 0.3, 1)}
        for s in range(8)
        for i in range(3)
        for j in range(2)
    ]
    spec = AnalysisSpec(dvs=["y"], within=["a", "b"], subject="subject")
    data, _ = normalise(pd.DataFrame(rows), spec)
    cells = cell_means(data, "y", spec)
    expected, got = rm_anova(cells), mixed_anova(cells)
    assert list(got) == list(expected)
    for name in expected:
        for field in ("F", "p", "eps_gg", "p_gg", "np2", "ng2", "SS", "SS_error"):
            a, b = getattr(got[name], field), getattr(expected[name], field)
            assert math.isclose(a, b, rel_tol=1e-9), (name, field, a, b)


def test_two_within_one_between_names_every_effect_and_reports_group_cells() -> None:
    rng = np.random.default_rng(2)
    rows = [
        {"subject": f"{v}{s}", "view": v, "planner": p, "layout": lay, "y": rng.normal(4 if p == "fov" else 2, 1)}
        for v in ("top_down", "first_person")
        for s in range(5)
        for p in ("baseline", "fov")
        for lay in ("island", "u_shaped")
    ]
    result = analyze(
        pd.DataFrame(rows), AnalysisSpec(dvs=["y"], within=["planner", "layout"], between=["view"], subject="subject")
    )["y"]
    assert list(result.effects) == [
        "planner",
        "layout",
        "view",
        "planner:layout",
        "planner:view",
        "layout:view",
        "planner:layout:view",
    ]
    assert result.between == ["view"] and result.levels["view"] == ["first_person", "top_down"]
    assert len(result.descriptives) == 8 and all(c.n == 5 for c in result.descriptives)
    assert result.effects["planner"].p is not None and result.effects["planner"].p < 0.01


def test_a_factor_that_varies_within_a_subject_is_refused_as_between() -> None:
    frame = split_plot([4, 4], 2, seed=1)
    frame.loc[0, "view"] = "v1"  # subject g0s0 now has rows at both levels
    with pytest.raises(AnalysisInputError, match="not a between-subject factor: subject"):
        ours(frame, ["planner"], ["view"])


def test_a_factor_cannot_be_within_and_between() -> None:
    with pytest.raises(ValueError, match="both a within and a between"):
        AnalysisSpec(dvs=["y"], within=["planner"], between=["planner"])


def test_one_subject_per_group_leaves_no_error_df() -> None:
    with pytest.raises(AnalysisInputError, match="no error degrees of freedom"):
        ours(split_plot([1, 1], 2, seed=1), ["planner"], ["view"])


def test_the_cli_runs_the_mixed_design_and_reports_it(tmp_path: Path) -> None:
    from .helpers import run_cli, run_cli_json

    frame = split_plot([4, 5], 3, seed=8).rename(columns={"subject": "participant_id"})
    path = tmp_path / "trials.csv"
    frame.to_csv(path, index=False)
    out = run_cli_json("analyze", path, "--dv", "y", "--within", "planner", "--between", "view")
    effects = ours(frame.rename(columns={"participant_id": "subject"}), ["planner"], ["view"])
    assert out["y"]["between"] == ["view"]
    assert set(out["y"]["effects"]) == {"planner", "view", "planner:view"}
    assert math.isclose(out["y"]["effects"]["planner:view"]["F"], effects["planner:view"].F)
    report = tmp_path / "report"
    proc = run_cli("analyze", path, "--dv", "y", "--within", "planner", "--between", "view", "--report", report)
    assert proc.returncode == 0, proc.stderr
    text = (report / "report.md").read_text(encoding="utf-8")
    assert "Mixed-design ANOVA" in text and "view between subjects" in text
