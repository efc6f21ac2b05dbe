"""Simple main effects of the first factor within each level of the second: paired t-tests.

For every level b of the second factor and every pair of levels of the first, the subjects'
means in the two cells are compared with `scipy.stats.ttest_rel`. Further factors (k > 2) are
averaged within subject first. The family for Holm's correction is all tests of one DV, as in
the paper's analysis (and the Maxwell & Delaney reference values).
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
from scipy import stats

from steakhouse.analysis.models import SimpleEffect, finite
from steakhouse.analysis.prepare import CellMeans


def _two_factor_means(cells: CellMeans) -> pd.DataFrame:
    """Subjects × (A, B) cell means, averaging over any further factors."""
    a, b = cells.factors[0], cells.factors[1]
    if len(cells.factors) == 2:
        return cells.wide
    return cells.wide.T.groupby(level=[a, b], sort=False).mean().T


def _corrected(p: np.ndarray, method: str) -> np.ndarray:
    """Holm's step-down or Bonferroni's adjusted p values (statsmodels' `multipletests` gives the
    same; it also runs a full garbage collection per call, which `steakhouse power` cannot afford)."""
    m = len(p)
    if method == "bonferroni":
        return np.minimum(1.0, p * m)
    order = np.argsort(p)
    stepped = np.maximum.accumulate((m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.minimum(1.0, stepped)
    return adjusted


def _adjust(p_values: list[float], method: str) -> list[float]:
    """Multiple-test correction over the defined p values; undefined ones stay undefined."""
    p = np.asarray(p_values, dtype=float)
    adjusted = np.full_like(p, np.nan)
    defined = np.isfinite(p)
    if defined.any():
        adjusted[defined] = _corrected(p[defined], method)
    return adjusted.tolist()


def simple_effects(cells: CellMeans) -> list[SimpleEffect]:
    if len(cells.factors) < 2:
        return []
    a, b = cells.factors[0], cells.factors[1]
    means = _two_factor_means(cells)
    raw: list[dict] = []
    for b_level in cells.levels[b]:
        for first, second in itertools.combinations(cells.levels[a], 2):
            x = means[(first, b_level)].to_numpy(dtype=float)
            y = means[(second, b_level)].to_numpy(dtype=float)
            diff = x - y
            sd = float(np.std(diff, ddof=1))
            # Differences that vary only by rounding noise have no usable t (it would be huge
            # and meaningless), so the test is reported as undefined.
            if sd <= 1e-12 * max(float(np.max(np.abs(x))), float(np.max(np.abs(y))), 1e-300):
                t_value, p_value, dz = np.nan, np.nan, np.nan
            else:
                test = stats.ttest_rel(x, y)
                t_value, p_value = float(test.statistic), float(test.pvalue)
                dz = float(np.mean(diff)) / sd
            raw.append(
                {
                    "factor": a,
                    "levels": (first, second),
                    "by": b,
                    "by_level": b_level,
                    "n": len(diff),
                    "mean_diff": float(np.mean(diff)),
                    "t": t_value,
                    "df": len(diff) - 1,
                    "p": p_value,
                    "cohen_dz": dz,
                }
            )
    holm = _adjust([r["p"] for r in raw], "holm")
    bonferroni = _adjust([r["p"] for r in raw], "bonferroni")
    return [
        SimpleEffect(
            **{**r, "t": finite(r["t"]), "p": finite(r["p"]), "cohen_dz": finite(r["cohen_dz"])},
            p_holm=finite(h),
            p_bonferroni=finite(bf),
        )
        for r, h, bf in zip(raw, holm, bonferroni, strict=True)
    ]
