"""Cell descriptives and the within-subject error bars used by the interaction plots."""

from __future__ import annotations

import numpy as np
import pandas as pd

from steakhouse.analysis.models import CellStats, finite
from steakhouse.analysis.prepare import CellMeans


def cell_stats(cells: CellMeans) -> list[CellStats]:
    """Mean, sd (n - 1) and n of the subjects' means in every design cell."""
    out = []
    for column in cells.wide.columns:
        values = cells.wide[column].to_numpy(dtype=float)
        key = column if isinstance(column, tuple) else (column,)
        out.append(
            CellStats(
                levels=dict(zip(cells.factors, key, strict=True)),
                n=len(values),
                mean=finite(values.mean()),
                sd=finite(values.std(ddof=1)),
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
