"""Interaction plots as PNG bytes.

Drawn on a bare `matplotlib.figure.Figure` with the Agg canvas: no pyplot state machine, no
display, safe to call from a server worker thread.
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from steakhouse.analysis.descriptives import within_subject_se
from steakhouse.analysis.prepare import CellMeans

ERROR_BAR_CAPTION = "Error bars: ±1 within-subject standard error (Cousineau–Morey)."


def _plot_table(cells: CellMeans):
    """Subjects × (first, second) means; further factors are averaged within subject."""
    if len(cells.factors) <= 2:
        return cells.wide
    a, b = cells.factors[0], cells.factors[1]
    return cells.wide.T.groupby(level=[a, b], sort=False).mean().T


def interaction_png(cells: CellMeans, dpi: int = 120) -> bytes:
    """Mean DV per level of the second factor, one line per level of the first."""
    table = _plot_table(cells)
    means = table.mean(axis=0)
    errors = within_subject_se(table)

    figure = Figure(figsize=(6.4, 4.2), dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    first = cells.factors[0]
    if len(cells.factors) == 1:
        levels = cells.levels[first]
        x = np.arange(len(levels))
        y = [means[(level,)] for level in levels]
        e = [errors[(level,)] for level in levels]
        axes.errorbar(x, y, yerr=e, marker="o", capsize=4)
        axes.set_xticks(x, levels)
        axes.set_xlabel(first)
    else:
        second = cells.factors[1]
        x_levels = cells.levels[second]
        lines = cells.levels[first]
        x = np.arange(len(x_levels))
        # Small horizontal dodge so error bars of different lines do not hide each other.
        offsets = np.linspace(-0.06, 0.06, len(lines)) if len(lines) > 1 else [0.0]
        for offset, level in zip(offsets, lines, strict=True):
            y = [means[(level, b)] for b in x_levels]
            e = [errors[(level, b)] for b in x_levels]
            axes.errorbar(x + offset, y, yerr=e, marker="o", capsize=4, label=str(level))
        axes.set_xticks(x, x_levels)
        axes.set_xlabel(second)
        axes.legend(title=first, frameon=False)
    axes.set_ylabel(cells.dv)
    axes.set_title(f"{cells.dv} (n = {cells.n_subjects})")
    axes.grid(axis="y", alpha=0.3)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()
