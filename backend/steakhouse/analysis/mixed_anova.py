"""Mixed-design ANOVA: within-subject factors crossed with between-subject factors.

A study can make the view a between-subject factor (each participant plays one view), so the
planner × layout × view analysis has within and between strata. This generalises
`rm_anova`'s contrast formulation with a between-subject design matrix, the multivariate-GLM
route of R's `car::Anova`/afex and SPSS GLM (O'Brien & Kaiser 1985; Maxwell & Delaney ch. 14):

- For a within term W (p orthonormal contrasts, `rm_anova.contrast_matrix`) the subjects' scores
  Z = Y Cᵀ are regressed on X, the between design: an intercept and the effect-coded (sum-to-zero)
  columns of every between main effect and interaction (full factorial). E = residual SSCP,
  df_e = n − rank X.
- A hypothesis on the coefficient rows R of X (the intercept for W itself; the columns of a
  between term T for W:T) has SSCP H = Bᵣᵀ [(XᵀX)⁻¹]ᵣᵣ⁻¹ Bᵣ. Sphericity-assumed univariate test:
  SS = tr H, SS_error = tr E, df1 = p·q, df2 = p·df_e (q = |R|), Greenhouse-Geisser ε from
  S = E / df_e as in `rm_anova`.
- Between-only terms use the same with Z the subjects' cell sums / √c (p = 1), so SS is the
  textbook c·Σ n_g (ȳ_g − ȳ)².

Effect coding makes every test type III (unweighted means): with unequal group sizes this is
what R/afex and SPSS report by default; with no between factor the intercept hypothesis is
n·|mean Z|², exactly `rm_anova` (tests/analysis compare both, a textbook split-plot partition and
statsmodels' OLS type III on the contrast scores).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

from steakhouse.analysis.models import EffectResult
from steakhouse.analysis.prepare import AnalysisInputError, CellMeans
from steakhouse.analysis.rm_anova import contrast_matrix, effect_row, effect_terms


def _effect_coded(values: pd.Series, levels: list[str]) -> np.ndarray:
    """n × (k-1): level j < k-1 → unit column j, the last level → −1 in every column."""
    k = len(levels)
    index = values.map({level: i for i, level in enumerate(levels)}).to_numpy(dtype=int)
    coded = np.zeros((len(values), k - 1))
    for row, i in enumerate(index):
        if i == k - 1:
            coded[row, :] = -1.0
        else:
            coded[row, i] = 1.0
    return coded


def between_design(cells: CellMeans) -> tuple[np.ndarray, dict[tuple[int, ...], list[int]]]:
    """X (intercept first) and, per between term (indices into `cells.between`), its columns."""
    groups = cells.groups.loc[cells.wide.index]
    coded = [_effect_coded(groups[f], cells.between_levels[f]) for f in cells.between]
    columns: list[np.ndarray] = [np.ones((len(groups), 1))]
    where: dict[tuple[int, ...], list[int]] = {}
    width = 1
    for term in effect_terms(cells.between):
        block = coded[term[0]]
        for factor in term[1:]:
            block = np.einsum("ni,nj->nij", block, coded[factor]).reshape(len(groups), -1)
        where[term] = list(range(width, width + block.shape[1]))
        width += block.shape[1]
        columns.append(block)
    return np.hstack(columns), where


def _check_groups(cells: CellMeans, x: np.ndarray) -> int:
    """df of the error: every between cell needs a subject, and some group needs two."""
    if not cells.between:
        return len(x) - 1
    counts = cells.groups.loc[cells.wide.index].value_counts()
    expected = math.prod(len(cells.between_levels[f]) for f in cells.between)
    if len(counts) < expected:
        present = {tuple(map(str, k)) if isinstance(k, tuple) else (str(k),) for k in counts.index}
        empty = [
            ", ".join(f"{f}={v}" for f, v in zip(cells.between, combo, strict=True))
            for combo in itertools.product(*(cells.between_levels[f] for f in cells.between))
            if combo not in present
        ]
        raise AnalysisInputError(f"{cells.dv}: no complete subject in the between-subject group(s) {'; '.join(empty)}")
    df_error = len(x) - int(np.linalg.matrix_rank(x))
    if df_error < 1:
        raise AnalysisInputError(
            f"{cells.dv}: {len(x)} subjects in {expected} between-subject groups leave no error degrees of freedom"
        )
    return df_error


def mixed_anova(cells: CellMeans) -> dict[str, EffectResult]:
    """The ANOVA table keyed like `rm_anova` (`A`, `B`, `A:B`, …) over within + between factors,
    within factors' names first in every interaction."""
    y = cells.wide.to_numpy(dtype=float)
    c = y.shape[1]
    n_levels = [len(cells.levels[f]) for f in cells.factors]
    x, where = between_design(cells)
    df_error = _check_groups(cells, x)
    xtx_inv = np.linalg.inv(x.T @ x)
    coef_rows: dict[tuple[int, ...], list[int]] = {(): [0], **where}
    noise = 1e-12 * float(np.sum(y**2))

    within_terms: list[tuple[int, ...]] = [(), *effect_terms(cells.factors)]
    between_terms: list[tuple[int, ...]] = [(), *effect_terms(cells.between)]
    raw: dict[tuple[tuple[int, ...], tuple[int, ...]], tuple[float, float, float, float, float]] = {}
    errors: dict[tuple[int, ...], float] = {}
    for w in within_terms:
        matrix = contrast_matrix(n_levels, w) if w else np.full((1, c), 1 / np.sqrt(c))
        scores = y @ matrix.T
        coef, *_ = np.linalg.lstsq(x, scores, rcond=None)
        residual = scores - x @ coef
        e = residual.T @ residual
        p = e.shape[0]
        s = e / df_error
        trace, trace_sq = float(np.trace(s)), float(np.trace(s @ s))
        eps = 1.0 if p == 1 else (trace**2 / (p * trace_sq) if trace_sq > 0 else math.nan)
        ss_error = float(np.trace(e))
        errors[w] = 0.0 if ss_error <= noise else ss_error
        for b in between_terms:
            if not w and not b:
                continue  # the grand mean is not an effect
            rows = coef_rows[b]
            part = coef[rows]
            h = part.T @ np.linalg.solve(xtx_inv[np.ix_(rows, rows)], part)
            ss = float(np.trace(h))
            raw[(w, b)] = (0.0 if ss <= noise else ss, errors[w], eps, float(p * len(rows)), float(p * df_error))
    all_errors = sum(errors.values())

    names = (*cells.factors, *cells.between)
    offset = len(cells.factors)
    results: dict[str, EffectResult] = {}
    for term in effect_terms(names):
        w = tuple(i for i in term if i < offset)
        b = tuple(i - offset for i in term if i >= offset)
        ss, ss_error, eps, df1, df2 = raw[(w, b)]
        results[":".join(names[i] for i in term)] = effect_row(ss, ss_error, eps, df1, df2, all_errors)
    return results
