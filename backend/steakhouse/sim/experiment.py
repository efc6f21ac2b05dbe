"""The paper's simulation table: fov_aware vs baseline, paired by seed.

Both planners play the same layouts with the same seeds against the same simulated human (FOV
120, kb_delay 3 by default), so each (layout, seed) gives one paired difference. For each measure
of `METRICS` — timesteps to finish, total low-level actions (the paper's measure), the mean KB
gap (Hypothesis 1) and interruptions (Hypothesis 2) — the paired test is a Wilcoxon signed-rank
test (scipy) with a paired t-test beside it, per layout and over all layouts.

The default layouts are the simulation set (the paper's six); `layout_set("others")` gives the
original maps outside it, where the same direction is expected.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from steakhouse.agents.humans import GREEDY, HumanSpec
from steakhouse.domain.layout import Layout, available_layouts, generate_layout, sim_set
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import Summary, episode_jobs, make_config, map_ordered, run_one, summarise

PLANNERS = ("fov_aware", "baseline")
METRICS = ("timesteps", "actions", "kb_gap_mean", "interruptions")
LAYOUT_SETS = ("sim", "others", "all", "generated:N")


def layout_set(name: str) -> list[Layout]:
    """`sim`: the simulation set; `others`: the original maps outside it (the practice kitchen is
    not one); `all`: both; `generated:N`: N generated kitchens, seeds 0…N-1
    (domain/kitchen_gen.py), that no planner was tuned on."""
    if name.startswith("generated:"):
        count = name.removeprefix("generated:")
        if not count.isdigit() or int(count) < 1:
            raise ValueError(f"generated:N needs a positive number of kitchens, got {name!r}")
        return [generate_layout(seed) for seed in range(int(count))]
    if name not in LAYOUT_SETS:
        raise ValueError(f"layout set must be one of {', '.join(LAYOUT_SETS)}, got {name!r}")
    sim = sim_set()
    if name == "sim":
        return sim
    names = {lay.name for lay in sim}
    others = [lay for lay in available_layouts().values() if lay.name not in names and lay.family != "practice"]
    others.sort(key=lambda lay: lay.name)
    return others if name == "others" else sim + others


@dataclass
class PaperTable:
    results: list[EpisodeResult]
    per_layout: list[Summary]
    overall: list[Summary]
    paired: dict[str, Any]  # metric -> paired test over all layouts
    paired_per_layout: dict[str, dict[str, Any]]  # layout -> metric -> paired test
    human: HumanSpec = GREEDY  # the simulated human of every episode

    def to_json(self) -> dict[str, Any]:
        return {
            "metrics": list(METRICS),
            "per_layout": [s.to_dict() for s in self.per_layout],
            "overall": [s.to_dict() for s in self.overall],
            "paired_test": self.paired,
            "paired_test_per_layout": self.paired_per_layout,
            **self.human.describe(),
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
    scheduler: str | None = None,
    progress: Callable[[EpisodeResult], None] | None = None,
    human: HumanSpec = GREEDY,
) -> PaperTable:
    """`human`: the simulated human both planners play with (agents/humans/; greedy, the robot's
    own model, by default)."""
    # Both planners' episodes in one sweep: one cluster, and no worker idles between planners.
    jobs = [
        job
        for planner in PLANNERS
        for job in episode_jobs(layouts, make_config(planner, params, human=human), runs, seed, clock)
    ]
    results = map_ordered(run_one, jobs, workers=workers, scheduler=scheduler, progress=progress)
    per_layout = {
        lay.name: {m: paired_test([r for r in results if r.layout == lay.name], m) for m in METRICS} for lay in layouts
    }
    return PaperTable(
        results=results,
        per_layout=summarise(results),
        overall=summarise(results, by=("planner",)),
        paired={m: paired_test(results, m) for m in METRICS},
        paired_per_layout=per_layout,
        human=human,
    )


def format_paired(table: PaperTable) -> str:
    """One line per layout (and one overall) and measure: the means, the difference, the p values."""
    header = ("layout", "measure", "fov_aware", "baseline", "diff", "better f/b/tie", "Wilcoxon p", "t-test p")
    rows = []
    for layout, tests in [*table.paired_per_layout.items(), ("all", table.paired)]:
        for metric, t in tests.items():
            rel = t["relative_difference"]
            rows.append(
                (
                    layout,
                    metric,
                    f"{t['mean_fov_aware']:.2f}",
                    f"{t['mean_baseline']:.2f}",
                    f"{t['mean_difference']:+.2f}" + (f" ({100 * rel:+.1f}%)" if rel is not None else ""),
                    f"{t['fov_aware_better']}/{t['baseline_better']}/{t['ties']}",
                    f"{t['wilcoxon_p']:.2g}" if "wilcoxon_p" in t else "-",
                    f"{t['t_p']:.2g}" if "t_p" in t else "-",
                )
            )
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *rows)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
