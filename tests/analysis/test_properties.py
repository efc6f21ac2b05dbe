"""Invariances any correct repeated-measures ANOVA has, checked on generated designs."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from steakhouse.analysis import AnalysisSpec, DvAnalysis, analyze

from .strategies import designs, factors_of

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# Fields that do not depend on the scale or subject offsets of the DV.
SCALE_FREE = ("df1", "df2", "F", "p", "eps_gg", "p_gg", "np2")


def result_of(frame: pd.DataFrame) -> DvAnalysis:
    return analyze(frame, AnalysisSpec(dvs=["y"], within=factors_of(frame), subject="subject"))["y"]


def well_conditioned(result: DvAnalysis) -> bool:
    """Every effect has an error term clearly above rounding noise, so ratios are stable."""
    total = sum(e.SS + e.SS_error for e in result.effects.values())
    return total > 0 and all(e.F is not None and e.SS_error > 1e-6 * total for e in result.effects.values())


def same(a: float | None, b: float | None, rel: float = 1e-7) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=rel, abs_tol=1e-10)


def assert_effects_equal(a: DvAnalysis, b: DvAnalysis, fields=SCALE_FREE) -> None:
    assert a.effects.keys() == b.effects.keys()
    for name in a.effects:
        for field in fields:
            x, y = getattr(a.effects[name], field), getattr(b.effects[name], field)
            assert same(x, y), f"{name}.{field}: {x} vs {y}"


@SETTINGS
@given(frame=designs(max_factors=3), seed=st.integers(0, 2**32 - 1))
def test_subject_labels_and_row_order_do_not_matter(frame: pd.DataFrame, seed: int) -> None:
    base = result_of(frame)
    assume(well_conditioned(base))
    rng = np.random.default_rng(seed)
    subjects = frame["subject"].unique()
    relabel = dict(zip(subjects, rng.permutation([f"z{i}" for i in range(len(subjects))]), strict=True))
    shuffled = frame.assign(subject=frame["subject"].map(relabel)).sample(
        frac=1.0, random_state=np.random.RandomState(seed % 2**32)
    )
    other = result_of(shuffled)
    assert_effects_equal(base, other, (*SCALE_FREE, "SS", "SS_error", "ng2"))
    for s, t in zip(base.simple_effects, other.simple_effects, strict=True):
        assert same(s.t, t.t) and same(s.p_holm, t.p_holm)


@SETTINGS
@given(frame=designs(max_factors=3), offsets=st.lists(st.integers(-(10**4), 10**4), min_size=8, max_size=8))
def test_a_constant_per_subject_changes_no_within_effect(frame: pd.DataFrame, offsets: list[float]) -> None:
    base = result_of(frame)
    assume(well_conditioned(base))
    shift = dict(zip(sorted(frame["subject"].unique()), offsets, strict=False))
    moved = result_of(frame.assign(y=frame["y"] + frame["subject"].map(shift)))
    # ng2 legitimately changes: its denominator holds the between-subject SS.
    assert_effects_equal(base, moved, (*SCALE_FREE, "SS", "SS_error"))
    for s, t in zip(base.simple_effects, moved.simple_effects, strict=True):
        assert same(s.t, t.t) and same(s.p, t.p) and same(s.mean_diff, t.mean_diff, 1e-6)


@SETTINGS
@given(frame=designs(), scale=st.floats(0.01, 100), shift=st.floats(-1e3, 1e3))
def test_a_positive_linear_change_of_units_scales_only_ss(frame: pd.DataFrame, scale: float, shift: float) -> None:
    base = result_of(frame)
    assume(well_conditioned(base))
    changed = result_of(frame.assign(y=frame["y"] * scale + shift))
    assert_effects_equal(base, changed, (*SCALE_FREE, "ng2"))
    for name, effect in base.effects.items():
        assert same(changed.effects[name].SS, effect.SS * scale**2, 1e-6)


@SETTINGS
@given(frame=designs(), copies=st.integers(2, 3))
def test_identical_repeated_rows_average_to_the_same_analysis(frame: pd.DataFrame, copies: int) -> None:
    base = result_of(frame)
    assume(well_conditioned(base))
    repeated = result_of(pd.concat([frame] * copies, ignore_index=True))
    assert repeated.averaged and repeated.max_rows_per_cell == copies
    assert not base.averaged
    assert_effects_equal(base, repeated, (*SCALE_FREE, "SS", "SS_error", "ng2"))


@SETTINGS
@given(frame=designs())
def test_renaming_levels_permutes_cells_but_not_the_anova(frame: pd.DataFrame) -> None:
    base = result_of(frame)
    assume(well_conditioned(base))
    # Reversing the level names reverses their sort order, so cells and contrasts reorder.
    renamed = frame.copy()
    for factor in factors_of(frame):
        levels = sorted(frame[factor].unique())
        renamed[factor] = frame[factor].map(dict(zip(levels, reversed(levels), strict=True)))
    assert_effects_equal(base, result_of(renamed), (*SCALE_FREE, "SS", "SS_error", "ng2"))
