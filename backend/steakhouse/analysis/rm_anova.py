"""k-way fully within-subject repeated-measures ANOVA.

Everything comes from the within-subject contrasts (statsmodels' `AnovaRM` gives the same F, dfs
and p for these complete, balanced designs; tests/analysis compares against it and against
published reference values, and it is ~100 times slower, which `steakhouse power` cannot
afford over thousands of simulated studies): for an effect,
the subjects × cells matrix is multiplied by the Kronecker product of orthonormal contrasts for
the factors in the effect and a normalised averaging vector for the others. With S the sample
covariance of those p contrast scores,

    eps_GG = tr(S)^2 / (p * tr(S @ S)),   SS_error = (n - 1) tr(S),   SS = n * |mean scores|^2

with p contrasts, df1 = p, df2 = (n - 1) p and F = (SS / df1) / (SS_error / df2). This is the
textbook (Greenhouse & Geisser 1959; Maxwell & Delaney ch. 12) formulation and the one R/afex,
SPSS and pingouin use. The corrected p multiplies both dfs by epsilon and asks scipy's F
distribution.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy import stats

from steakhouse.analysis.models import EffectResult, finite
from steakhouse.analysis.prepare import CellMeans


def effect_terms(factors: tuple[str, ...]) -> list[tuple[int, ...]]:
    """All main effects and interactions as factor-index tuples, smallest order first."""
    return [
        combo for order in range(1, len(factors) + 1) for combo in itertools.combinations(range(len(factors)), order)
    ]


def effect_name(factors: tuple[str, ...], term: tuple[int, ...]) -> str:
    return ":".join(factors[i] for i in term)


def orthonormal_contrasts(k: int) -> np.ndarray:
    """(k-1) × k matrix with orthonormal rows, each orthogonal to the constant vector."""
    # QR of [1 | I] gives an orthonormal basis whose first vector is constant; the rest span
    # its complement. Any such basis gives the same epsilon and SS.
    basis, _ = np.linalg.qr(np.column_stack([np.ones(k), np.eye(k)[:, : k - 1]]))
    return basis[:, 1:].T


def contrast_matrix(n_levels: list[int], term: tuple[int, ...]) -> np.ndarray:
    matrix = np.ones((1, 1))
    for index, k in enumerate(n_levels):
        part = orthonormal_contrasts(k) if index in term else np.full((1, k), 1 / np.sqrt(k))
        matrix = np.kron(matrix, part)
    return matrix


def _ratio(numerator: float, denominator: float) -> float:
    """A ratio of sums of squares; undefined (NaN) when the data have no variance at all."""
    return numerator / denominator if denominator > 0 else math.nan


def _denoise(value: float, noise: float) -> float:
    return 0.0 if value <= noise else value


def effect_row(ss: float, ss_error: float, eps: float, df1: float, df2: float, all_errors: float) -> EffectResult:
    """One table row from its sums of squares: F, p, the GG-corrected p, partial and generalised
    eta squared (`all_errors`: every error stratum's SS, subjects included; Olejnik & Algina
    2003 with every factor manipulated)."""
    if ss_error == 0.0:  # no error variance: F is 0/0 or infinite, neither is reportable
        f_value = p_value = eps = math.nan
    elif ss == 0.0:  # equal means: exactly F = 0
        f_value, p_value = 0.0, 1.0
    else:
        f_value = (ss / df1) / (ss_error / df2)
        p_value = float(stats.f.sf(f_value, df1, df2))
    p_gg = stats.f.sf(f_value, eps * df1, eps * df2) if np.isfinite(eps) else math.nan
    return EffectResult(
        df1=df1,
        df2=df2,
        F=finite(f_value),
        p=finite(p_value),
        eps_gg=finite(eps),
        p_gg=finite(p_gg),
        np2=finite(_ratio(ss, ss + ss_error)),
        ng2=finite(_ratio(ss, ss + all_errors)),
        SS=ss,
        SS_error=ss_error,
    )


def rm_anova(cells: CellMeans) -> dict[str, EffectResult]:
    """The ANOVA table of a complete CellMeans, keyed `A`, `B`, `A:B`, … (docs/architecture.md)."""
    y = cells.wide.to_numpy(dtype=float)
    n = y.shape[0]
    n_levels = [len(cells.levels[f]) for f in cells.factors]

    # Sums of squares below this are rounding noise of the data's magnitude, not variance;
    # statsmodels would otherwise turn 1e-31 / 0 into a large F with a tiny p.
    noise = 1e-12 * float(np.sum(y**2))
    terms = effect_terms(cells.factors)
    ss: dict[tuple[int, ...], tuple[float, float, float, int]] = {}
    for term in terms:
        scores = y @ contrast_matrix(n_levels, term).T
        cov = np.atleast_2d(np.cov(scores, rowvar=False, ddof=1))
        p = cov.shape[0]
        trace = float(np.trace(cov))
        trace_sq = float(np.trace(cov @ cov))
        eps = 1.0 if p == 1 else _ratio(trace**2, p * trace_sq)
        ss_effect = n * float(np.sum(scores.mean(axis=0) ** 2))
        ss_error = (n - 1) * trace
        ss[term] = (_denoise(ss_effect, noise), _denoise(ss_error, noise), eps, p)

    subject_means = y.mean(axis=1)
    ss_subjects = y.shape[1] * float(np.sum((subject_means - subject_means.mean()) ** 2))
    ss_all_errors = sum(err for _, err, _, _ in ss.values())

    results: dict[str, EffectResult] = {}
    for term in terms:
        ss_effect, ss_error, eps, contrasts = ss[term]
        df1, df2 = float(contrasts), float((n - 1) * contrasts)
        results[effect_name(cells.factors, term)] = effect_row(
            ss_effect, ss_error, eps, df1, df2, ss_all_errors + ss_subjects
        )
    return results
