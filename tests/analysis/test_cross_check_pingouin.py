"""Cross-check against pingouin.rm_anova (an independent implementation) on generated data and
on pingouin's `rm_anova` dataset, which has NaN values (our --drop-incomplete = its listwise
deletion)."""

from __future__ import annotations

import math

import pandas as pd
import pingouin as pg
from hypothesis import HealthCheck, assume, given, settings
from steakhouse.analysis import AnalysisSpec, analyze

from .strategies import designs, factors_of

REL = 1e-8


def pingouin_table(frame: pd.DataFrame, within: list[str], subject: str, dv: str):
    within_arg = within if len(within) > 1 else within[0]
    ng2 = pg.rm_anova(data=frame, dv=dv, within=within_arg, subject=subject, detailed=True, correction=True)
    np2 = pg.rm_anova(
        data=frame, dv=dv, within=within_arg, subject=subject, detailed=True, correction=True, effsize="np2"
    )
    return ng2, np2


def compare(frame: pd.DataFrame, within: list[str], subject: str, dv: str, drop: bool) -> None:
    ours = analyze(frame, AnalysisSpec(dvs=[dv], within=within, subject=subject, drop_incomplete=drop))[dv].effects
    ng2, np2 = pingouin_table(frame, within, subject, dv)
    ng2 = ng2[ng2["Source"] != "Error"].reset_index(drop=True)
    np2 = np2[np2["Source"] != "Error"].reset_index(drop=True)
    names = list(ours)
    assert len(ng2) == len(names)
    df1_col = "ddof1" if "ddof1" in ng2 else "DF"
    for i, name in enumerate(names):
        e = ours[name]
        row = ng2.iloc[i]
        assert row["Source"].replace(" * ", ":") == name
        assert e.df1 == row[df1_col]
        checks = {
            "F": (e.F, row["F"]),
            "p": (e.p, row["p_unc"]),
            "eps_gg": (e.eps_gg, row["eps"]),
            "ng2": (e.ng2, row["ng2"]),
            "np2": (e.np2, np2.iloc[i]["np2"]),
            "SS": (e.SS, row["SS"]),
        }
        if "p_GG_corr" in row and not pd.isna(row["p_GG_corr"]):
            checks["p_gg"] = (e.p_gg, row["p_GG_corr"])
        for field, (mine, theirs) in checks.items():
            assert mine is not None and math.isclose(mine, theirs, rel_tol=REL, abs_tol=1e-12), (
                f"{name}.{field}: {mine} vs pingouin {theirs}"
            )


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frame=designs(max_factors=2))
def test_matches_pingouin_on_generated_designs(frame: pd.DataFrame) -> None:
    within = factors_of(frame)
    result = analyze(frame, AnalysisSpec(dvs=["y"], within=within, subject="subject"))["y"]
    total = sum(e.SS + e.SS_error for e in result.effects.values())
    assume(total > 0 and all(e.SS_error > 1e-6 * total for e in result.effects.values()))
    compare(frame, within, "subject", "y", drop=False)


def test_matches_pingouin_on_its_rm_anova_dataset_with_missing_values() -> None:
    data = pg.read_dataset("rm_anova")
    assert data["DesireToKill"].isna().sum() == 5
    within = ["Disgustingness", "Frighteningness"]
    compare(data, within, "Subject", "DesireToKill", drop=True)
    result = analyze(data, AnalysisSpec(dvs=["DesireToKill"], within=within, subject="Subject", drop_incomplete=True))[
        "DesireToKill"
    ]
    assert result.n_subjects == 93 - 5
    assert {d.subject for d in result.dropped_subjects} == {"2", "10", "42", "64", "80"}
