"""Scatter plots with a fitted line and its 95 % confidence band, one panel per measure.

Drawn on a bare `matplotlib.figure.Figure` with the Agg canvas (as analysis/plot.py): no pyplot
state machine, no display needed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from steakhouse.sim.observability import Study, band


def observability_figure(study: Study, measures: Sequence[str] | None = None) -> Figure:
    """Advantage (baseline − fov_aware) against each score (rows), per measure (columns)."""
    names = list(measures or study.fits)
    scores = (
        ("observability (static, visit-weighted)", [k.observability for k in study.kitchens], study.fits),
        ("seen share (human's tile and facing)", [k.seen for k in study.kitchens], study.fits_seen),
    )
    fig = Figure(figsize=(4.2 * len(names), 3.6 * len(scores)), layout="constrained")
    FigureCanvasAgg(fig)
    for row, (label, xs, fits) in enumerate(scores):
        x = np.asarray(xs, dtype=float)
        grid = np.linspace(x.min(), x.max(), 100)
        for i, m in enumerate(names):
            ax = fig.add_subplot(len(scores), len(names), row * len(names) + i + 1)
            y = np.array([k.advantage[m] for k in study.kitchens])
            f = fits[m]
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.scatter(x, y, s=14, alpha=0.7, color="tab:blue", edgecolors="none")
            if np.ptp(y) > 0:
                mean, lo, hi = band(x, y, grid)
                ax.fill_between(grid, lo, hi, color="tab:orange", alpha=0.25, lw=0, label="95 % band")
                ax.plot(grid, mean, color="tab:orange", lw=1.6, label="OLS fit")
            ax.set_title(f"{m}: slope {f.slope:+.2f}, p = {f.slope_p:.2g}", fontsize=10)
            ax.set_xlabel(label)
            ax.set_ylabel(f"{m}: baseline − fov_aware")
    fig.suptitle(f"FOV-aware advantage against observability, {len(study.kitchens)} generated kitchens", fontsize=11)
    return fig


def write_observability_plot(study: Study, base: Path) -> list[Path]:
    """`base`.png and `base`.svg; returns the paths written."""
    fig = observability_figure(study)
    base.parent.mkdir(parents=True, exist_ok=True)
    out = [base.with_suffix(".png"), base.with_suffix(".svg")]
    fig.savefig(out[0], dpi=130)
    fig.savefig(out[1], metadata={"Date": None})  # no timestamp: the same study gives the same file
    return out
