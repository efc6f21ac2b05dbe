"""How wrong can the robot's model of the human be before FOV-awareness stops paying?

The robot's planners model the greedy human of the original study with the run's FOV (120
degrees) and KB delay (3). This experiment plays both planners (fov_aware, baseline) against
simulated humans that are *not* that model (agents/humans/): for each model, 3-4 levels of its
parameter, and the greedy human itself as the reference row (every model reduces to it at its
greedy value). Everything is on held-out kitchens only, so no level was chosen by looking at them:
the three other original maps and ten held-out generated kitchens, with the episode seeds of
experiments/protocol.toml (sets `others` and `generated`; without that file, the same kitchens
and seeds 1000, 1001, ...). Both planners play the same kitchens and seeds against the same human,
so each (kitchen, seed) is one pair; per measure the row gives both means, the FOV-aware advantage
`diff_pct` = 100 (fov_aware - baseline) / baseline (negative: fov_aware better) and the Wilcoxon
signed-rank p of the pairs (None when every pair ties).

The levels were fixed before any run, from the issue's examples and the range where each model
stays a plausible person (a 60-180 degree field, a 1-10 tick acknowledgement, half-speed to
quarter-speed walking, ...); nothing is tuned on the results. Every episode keeps its kitchen's
horizon, as a study's trial keeps its time limit: a slow human may not finish (the rows' `completed`
says how often), and its timesteps then read the horizon.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from steakhouse.agents.humans import GREEDY, HumanSpec, make_human
from steakhouse.domain.layout import Layout, generate_layout, resolve_layout
from steakhouse.repo import REPO_ROOT
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import episode_jobs, make_config, map_ordered, run_one

PLANNERS = ("fov_aware", "baseline")
MEASURES = ("timesteps", "kb_gap_mean", "interruptions")
HELDOUT_GENERATED = 10  # of the protocol's held-out generated kitchens, the first ten


@dataclass(frozen=True)
class Sweep:
    """One parameter of one model and its levels, ordered from the greedy human outwards;
    `reference` is the parameter's value at which the model is the greedy human (for the plot)."""

    human: str
    param: str
    levels: tuple[float | int, ...]
    reference: str
    fixed: tuple[tuple[str, float | int], ...] = ()  # the model's other parameters, held at these

    def spec(self, level: float | int) -> HumanSpec:
        return make_human(self.human, {**dict(self.fixed), self.param: level})


SWEEPS: tuple[Sweep, ...] = (
    Sweep("boltzmann", "tau", (0.25, 1.0, 4.0), "0"),
    Sweep("epsilon", "epsilon", (0.1, 0.25, 0.5), "0"),
    # One perception parameter at a time: the other at the robot's model's value (the run's default).
    Sweep("mismatch", "fov_degrees", (180.0, 90.0, 60.0), "120", (("kb_delay", 3),)),
    Sweep("mismatch", "kb_delay", (1, 6, 10), "3", (("fov_degrees", 120.0),)),
    Sweep("forgetful", "forget_after", (40, 20, 10), "inf"),
    Sweep("slow", "k", (2, 3, 4), "1"),
)


@dataclass(frozen=True)
class Kitchen:
    layout: Layout
    first_seed: int  # its episode seeds are first_seed, first_seed + 1, ...


def heldout_kitchens(protocol: Path | None = None, generated: int = HELDOUT_GENERATED) -> list[Kitchen]:
    """The `others` maps and the first `generated` held-out generated kitchens of the protocol,
    each with its set's first episode seed (without the file: generator seeds 1000…, seed 1000)."""
    path = protocol or REPO_ROOT / "experiments" / "protocol.toml"
    others: list[str] = ["island_3", "peninsula_1", "u_shaped_1"]
    others_seed, gen_start, gen_seed = 1000, 1000, 1000
    if path.is_file():
        sets = tomllib.loads(path.read_text(encoding="utf-8"))["sets"]
        others = list(sets["others"]["layouts"])
        others_seed = int(sets["others"]["seeds"]["start"])
        gen_start = int(sets["generated"]["generator_seeds"]["start"])
        gen_seed = int(sets["generated"]["seeds"]["start"])
    kitchens = [Kitchen(resolve_layout(name), others_seed) for name in others]
    kitchens += [Kitchen(generate_layout(gen_start + i), gen_seed) for i in range(generated)]
    return kitchens


@dataclass(frozen=True)
class Level:
    """One row: a human (the reference greedy one has no param and level)."""

    human: HumanSpec
    param: str | None = None
    level: float | int | None = None


def levels(sweeps: Sequence[Sweep] = SWEEPS) -> list[Level]:
    return [Level(GREEDY)] + [Level(s.spec(v), s.param, v) for s in sweeps for v in s.levels]


def measure_row(results: Sequence[EpisodeResult], measure: str) -> dict[str, Any]:
    """Both planners' means over the pairs, the advantage in percent and the paired p."""
    by_key: dict[tuple[str, int], dict[str, float]] = {}
    for r in results:
        by_key.setdefault((r.layout, r.seed), {})[r.planner] = float(getattr(r, measure))
    pairs = np.array([(v["fov_aware"], v["baseline"]) for v in by_key.values() if len(v) == 2])
    if not len(pairs):
        raise ValueError("no paired episodes")
    a, b = pairs[:, 0], pairs[:, 1]
    p = None
    if len(pairs) >= 2 and np.any(a != b):
        p = float(stats.wilcoxon(a, b).pvalue)
    mean_a, mean_b = float(a.mean()), float(b.mean())
    return {
        "fov_aware": mean_a,
        "baseline": mean_b,
        "diff_pct": 100.0 * (mean_a - mean_b) / mean_b if mean_b else None,
        "p": p,
    }


def robustness(
    runs: int = 5,
    *,
    sweeps: Sequence[Sweep] = SWEEPS,
    kitchens: Sequence[Kitchen] | None = None,
    params: dict[str, Any] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[EpisodeResult], None] | None = None,
) -> dict[str, Any]:
    """`{"rows": [...], "runs", "kitchens", "episodes"}`: one row per level (the greedy reference
    first), as in the module docstring. All episodes go to one sweep."""
    kitchens = list(kitchens) if kitchens is not None else heldout_kitchens()
    rows_of = levels(sweeps)
    jobs: list[tuple[Any, ...]] = []
    spans: list[tuple[int, int]] = []
    for row in rows_of:
        start = len(jobs)
        for planner in PLANNERS:
            cfg = make_config(planner, params, human=row.human)
            for k in kitchens:
                jobs += episode_jobs([k.layout], cfg, runs, k.first_seed)
        spans.append((start, len(jobs)))
    results = map_ordered(run_one, jobs, workers=workers, scheduler=scheduler, progress=progress)
    rows = []
    for row, (lo, hi) in zip(rows_of, spans, strict=True):
        group = results[lo:hi]
        done = {p: float(np.mean([r.completed for r in group if r.planner == p])) for p in PLANNERS}
        rows.append(
            {
                "human": row.human.name,
                "param": row.param,
                "level": row.level,
                "label": row.human.label,
                "n_pairs": len(group) // len(PLANNERS),
                "completed": done,
                "measures": {m: measure_row(group, m) for m in MEASURES},
            }
        )
    return {
        "rows": rows,
        "runs": runs,
        "kitchens": [k.layout.name for k in kitchens],
        "episodes": len(results),
    }


def format_rows(data: dict[str, Any]) -> str:
    """A plain-text table: one line per level, each measure as fov_aware / baseline (diff%, p)."""
    header = ("human", "param", "level", "pairs", "completed f/b", *MEASURES)
    body = []
    for row in data["rows"]:
        cells = []
        for m in MEASURES:
            x = row["measures"][m]
            diff = "-" if x["diff_pct"] is None else f"{x['diff_pct']:+.1f}%"
            p = "-" if x["p"] is None else f"{x['p']:.2g}"
            cells.append(f"{x['fov_aware']:.2f} / {x['baseline']:.2f} ({diff}, p={p})")
        level = "" if row["level"] is None else f"{row['level']:g}"
        done = row["completed"]
        completed = f"{100 * done['fov_aware']:.0f}%/{100 * done['baseline']:.0f}%"
        body.append((row["human"], row["param"] or "", level, str(row["n_pairs"]), completed, *cells))
    widths = [max(len(r[i]) for r in (header, *body)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *body)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def sweep_by_name(names: Sequence[str]) -> list[Sweep]:
    """The sweeps of the named models (all of a model's parameters), in SWEEPS order."""
    known = sorted({s.human for s in SWEEPS})
    for name in names:
        if name not in known:
            raise ValueError(f"no robustness sweep for human {name!r}; known: {', '.join(known)}")
    return [s for s in SWEEPS if s.human in names]
