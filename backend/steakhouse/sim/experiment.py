"""The paper's simulation table: fov_aware vs baseline on the simulation set, paired by seed.

Both planners play the same layouts with the same seeds against the same simulated human (FOV
120, kb_delay 3 by default), so each (layout, seed) gives one paired difference. The paired test
is a Wilcoxon signed-rank test (scipy) on timesteps, with a paired t-test beside it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from steakhouse.domain.layout import Layout
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import Summary, make_config, run_many, summarise

PLANNERS = ("fov_aware", "baseline")


@dataclass
class PaperTable:
    results: list[EpisodeResult]
    per_layout: list[Summary]
    overall: list[Summary]
    paired: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        return {
            "per_layout": [s.to_dict() for s in self.per_layout],
            "overall": [s.to_dict() for s in self.overall],
            "paired_test": self.paired,
            "episodes": [r.summary() for r in self.results],
        }


def paired_test(results: Sequence[EpisodeResult], metric: str = "timesteps") -> dict[str, Any]:
    by_key: dict[tuple[str, int], dict[str, float]] = {}
    for r in results:
        by_key.setdefault((r.layout, r.seed), {})[r.planner] = float(getattr(r, metric))
    pairs = [(v["fov_aware"], v["baseline"]) for v in by_key.values() if len(v) == 2]
    a = np.array([p[0] for p in pairs])
    b = np.array([p[1] for p in pairs])
    diff = a - b
    out: dict[str, Any] = {
        "metric": metric,
        "n_pairs": len(pairs),
        "mean_fov_aware": float(a.mean()) if len(a) else None,
        "mean_baseline": float(b.mean()) if len(b) else None,
        "mean_difference": float(diff.mean()) if len(diff) else None,
        "relative_difference": float(diff.mean() / b.mean()) if len(b) and b.mean() else None,
        "fov_aware_better": int((diff < 0).sum()),
        "baseline_better": int((diff > 0).sum()),
        "ties": int((diff == 0).sum()),
    }
    if len(pairs) >= 2 and np.any(diff != 0):
        w = stats.wilcoxon(a, b)
        t = stats.ttest_rel(a, b)
        out.update(wilcoxon_W=float(w.statistic), wilcoxon_p=float(w.pvalue), t=float(t.statistic), t_p=float(t.pvalue))
    return out


def paper_table(
    layouts: Sequence[Layout],
    runs: int = 10,
    seed: int = 0,
    *,
    params: dict[str, Any] | None = None,
    clock: Callable[[], float] | None = None,
    workers: int = 1,
    progress: Callable[[EpisodeResult], None] | None = None,
) -> PaperTable:
    results: list[EpisodeResult] = []
    for planner in PLANNERS:
        cfg = make_config(planner, params)
        results += run_many(layouts, cfg, runs, seed, clock=clock, workers=workers, progress=progress)
    return PaperTable(
        results=results,
        per_layout=summarise(results),
        overall=summarise(results, by=("planner",)),
        paired={m: paired_test(results, m) for m in ("timesteps", "kb_gap_mean")},
    )
