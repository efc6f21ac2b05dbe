"""Cell descriptives and the within-subject error bars used by the interaction plots."""

from __future__ import annotations

import numpy as np
import pandas as pd

from steakhouse.analysis.models import CellStats, finite
from steakhouse.analysis.prepare import CellMeans


def cell_stats(cells: CellMeans) -> list[CellStats]:
    """Mean, sd (n - 1) and n of the subjects' means in every design cell (and, in a mixed
    design, every between-subject group)."""
    out = []
    if cells.between:
        groups = cells.groups.loc[cells.wide.index]
        keys = [tuple(map(str, row)) for row in groups[list(cells.between)].itertuples(index=False)]
        group_list = sorted(
            set(keys), key=lambda k: [cells.between_levels[f].index(v) for f, v in zip(cells.between, k, strict=True)]
        )
    else:
        keys, group_list = [()] * cells.n_subjects, [()]
    chosen = {group: np.array([k == group for k in keys]) for group in group_list}
    for column in cells.wide.columns:
        column_values = cells.wide[column].to_numpy(dtype=float)
        key = column if isinstance(column, tuple) else (column,)
        for group in group_list:
            values = column_values[chosen[group]]
            out.append(
                CellStats(
                    levels={
                        **dict(zip(cells.factors, key, strict=True)),
                        **dict(zip(cells.between, group, strict=True)),
                    },
                    n=len(values),
                    mean=finite(values.mean()) if len(values) else None,
                    sd=finite(values.std(ddof=1)) if len(values) > 1 else None,
                )
            )
    return out


def within_subject_se(wide: pd.DataFrame) -> pd.Series:
    """Cousineau–Morey standard errors per column of a subjects × conditions table.

    Between-subject spread says nothing about a within-subject comparison, so each subject's
    mean is removed before the SE is taken (Cousineau 2005), and the result is scaled by
    sqrt(c / (c - 1)) for c conditions (Morey 2008).
    """
    values = wide.to_numpy(dtype=float)
    c = values.shape[1]
    normalised = values - values.mean(axis=1, keepdims=True) + values.mean()
    se = normalised.std(axis=0, ddof=1) / np.sqrt(values.shape[0]) * np.sqrt(c / (c - 1))
    return pd.Series(se, index=wide.columns)
