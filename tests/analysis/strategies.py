"""Hypothesis strategies: small complete within-subject designs in long format."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays


@st.composite
def designs(draw: st.DrawFn, max_factors: int = 2) -> pd.DataFrame:
    """Long data `subject, f0, f1[, f2], y`: 3–8 subjects, 2–3 levels per factor."""
    n_factors = draw(st.integers(min_value=1, max_value=max_factors))
    n_levels = [draw(st.integers(min_value=2, max_value=3)) for _ in range(n_factors)]
    n_subjects = draw(st.integers(min_value=3, max_value=8))
    n_cells = int(np.prod(n_levels))
    values = draw(
        arrays(
            np.float64,
            (n_subjects, n_cells),
            # One decimal, like most measured DVs; keeps generated variance far above the
            # rounding-noise floor below which the analysis reports "no variance".
            elements=st.integers(-1000, 1000).map(lambda v: v / 10),
        )
    )
    cells = list(itertools.product(*(range(k) for k in n_levels)))
    rows = [
        {
            "subject": f"p{s}",
            **{f"f{i}": f"L{level}" for i, level in enumerate(cell)},
            "y": values[s, c],
        }
        for s in range(n_subjects)
        for c, cell in enumerate(cells)
    ]
    return pd.DataFrame(rows)


def factors_of(frame: pd.DataFrame) -> list[str]:
    return [c for c in frame.columns if c.startswith("f")]
