"""The robustness figure: the FOV-aware advantage against each human model's level, one panel
per model parameter (sim/robustness.py's rows), the greedy reference as each panel's first point.

y is diff_pct = 100 (fov_aware - baseline) / baseline per measure: below the zero line FOV-
awareness pays. A filled marker is a paired p < .05, an open one is not. Drawn on a bare
`Figure` with the Agg canvas (no pyplot state), as analysis/plot.py.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from steakhouse.sim.robustness import MEASURES, SWEEPS, Sweep

LABELS = {"timesteps": "timesteps", "kb_gap_mean": "KB gap", "interruptions": "interruptions"}
COLOURS = {"timesteps": "#1f77b4", "kb_gap_mean": "#d62728", "interruptions": "#2ca02c"}


def robustness_figure(data: dict[str, Any], sweeps: Sequence[Sweep] = SWEEPS) -> Figure:
    rows = data["rows"]
    reference = next(r for r in rows if r["human"] == "greedy")
    shown = [s for s in sweeps if any(r["human"] == s.human and r["param"] == s.param for r in rows)]
    cols = min(3, max(1, len(shown)))
    nrows = (len(shown) + cols - 1) // cols
    fig = Figure(figsize=(4.2 * cols, 3.2 * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, cols, squeeze=False)
    for i, sweep in enumerate(shown):
        ax = axes[i // cols][i % cols]
        level_rows = [reference] + [r for r in rows if r["human"] == sweep.human and r["param"] == sweep.param]
        ticks = [f"{sweep.reference}\n(greedy)"] + [f"{r['level']:g}" for r in level_rows[1:]]
        x = list(range(len(level_rows)))
        for m in MEASURES:
            y = [r["measures"][m]["diff_pct"] for r in level_rows]
            ax.plot(x, y, color=COLOURS[m], label=LABELS[m], linewidth=1.2)
            for xi, r, yi in zip(x, level_rows, y, strict=True):
                p = r["measures"][m]["p"]
                filled = p is not None and p < 0.05
                ax.plot([xi], [yi], "o", color=COLOURS[m], markerfacecolor=COLOURS[m] if filled else "white")
        ax.axhline(0.0, color="0.4", linewidth=0.8, linestyle="--")
        ax.set_xticks(x, ticks)
        ax.set_title(f"{sweep.human}: {sweep.param}", fontsize=10)
        ax.set_ylabel("fov_aware vs baseline (%)", fontsize=8)
        ax.tick_params(labelsize=8)
    for j in range(len(shown), nrows * cols):
        axes[j // cols][j % cols].set_visible(False)
    axes[0][0].legend(fontsize=7, loc="best")
    fig.suptitle(
        f"FOV-aware advantage by human model (below 0: fov_aware better; filled: p < .05; "
        f"{data['runs']} episode seed(s) x {len(data['kitchens'])} held-out kitchens)",
        fontsize=9,
    )
    return fig


def write_robustness_plot(data: dict[str, Any], stem: Path) -> list[Path]:
    """STEM.png and STEM.svg; the paths written."""
    fig = robustness_figure(data)
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(out[0], dpi=110)
    fig.savefig(out[1], metadata={"Date": None})  # no timestamp: the same data give the same file
    return out
