"""When does FOV-awareness pay? The paper explains its null result on the island kitchen by
observability ("the human can easily observe the environment"); this tests that explanation on
generated kitchens that no parameter was chosen on.

Per kitchen:
- a static observability score: for each floor tile and each of the 4 facings, the share of the
  kitchen's station tiles (dispensers, sink, board, grill, serving counter) inside the human's
  120° cone (perception/fov.py's table, the one visibility function); averaged over the facings,
  then over tiles weighted by how many ticks the human stood on each tile in the kitchen's
  baseline episodes (where it actually works; the unweighted floor average is kept beside it);
- beside it, the share the human actually had in view: the same share for each (tile, facing)
  the human stood in, weighted by its ticks there in the baseline episodes. With an unlimited,
  unoccluded 120° cone the static score is close to 1/3 in every kitchen (averaged over the four
  facings a cone covers a third of the directions, whatever the walls), so most of the variation
  between kitchens that the explanation is about lies in where the human looks while it works;
- the FOV-aware advantage on each measure: baseline − fov_aware per episode seed (positive: the
  FOV-aware robot does better), averaged over the kitchen's seeds.
Over kitchens, an ordinary least-squares fit advantage ~ score (each score on its own) gives the
slope with its p value and 95 % interval. The paper's explanation predicts a negative slope: the more the human
sees anyway, the less there is to show it.

Seeds, decided once before anything was measured: kitchens from generator seeds 2000, 2001, …
(`KITCHEN_SEED0`; distinct from the held-out protocol's 1000–1029 and from the 0…N-1 that
`paper-table --layouts generated:N` uses), episode seeds 0 … runs-1 on every kitchen, the same
for both planners. Episodes run through sim.runner's map_ordered (in this process, or on a Dask cluster), both
planners in one sweep; each worker counts the human's tile visits itself, so no trajectory crosses
processes.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import statsmodels.api as sm

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout, Pos, generate_layout
from steakhouse.domain.state import FACINGS
from steakhouse.perception.fov import FovConfig, fov_table
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import RunConfig, episode_jobs, make_config, map_ordered, run_one

KITCHEN_SEED0 = 2000
MEASURES = ("timesteps", "kb_gap_mean", "interruptions")
PLANNERS = ("fov_aware", "baseline")


def station_tiles(layout: Layout) -> tuple[Pos, ...]:
    return tuple(p for ch in tiles.REQUIRED_STATIONS for p in layout.positions(ch))


def tile_scores(layout: Layout, fov: FovConfig | None = None) -> dict[Pos, float]:
    """Per floor tile: the share of (facing, station tile) pairs with the station in the cone."""
    table = fov_table(layout, fov or FovConfig())
    stations = station_tiles(layout)
    return {
        pos: sum(table.visible(pos, f, s) for f in FACINGS for s in stations) / (len(FACINGS) * len(stations))
        for pos in layout.floor
    }


def pose_scores(layout: Layout, fov: FovConfig | None = None) -> dict[tuple[Pos, Pos], float]:
    """Per (floor tile, facing): the share of station tiles in the cone."""
    table = fov_table(layout, fov or FovConfig())
    stations = station_tiles(layout)
    return {
        (p, f): sum(table.visible(p, f, s) for s in stations) / len(stations) for p in layout.floor for f in FACINGS
    }


def seen_share(layout: Layout, poses: Mapping[tuple[Pos, Pos], int], fov: FovConfig | None = None) -> float:
    """The share of stations in view, weighted by the ticks the human spent in each (tile, facing)."""
    if not poses:
        raise ValueError("no poses to weight by")
    scores = pose_scores(layout, fov)
    return sum(scores[pf] * n for pf, n in poses.items()) / sum(poses.values())


def observability(layout: Layout, visits: Mapping[Pos, int] | None = None, fov: FovConfig | None = None) -> float:
    """The static score, weighted by `visits` (ticks the human stood on each tile); uniform over
    the floor without visits."""
    scores = tile_scores(layout, fov)
    if not visits:
        return float(np.mean(list(scores.values())))
    total = sum(visits.values())
    return sum(scores[p] * n for p, n in visits.items()) / total


Pose = tuple[Pos, Pos]  # (tile, facing)


def episode_visits(
    layout: Layout, config: RunConfig, seed: int, clock: object = None
) -> tuple[EpisodeResult, dict[Pose, int]]:
    """One recorded episode and the ticks the human spent in each (tile, facing) (a worker's unit
    of work: the trajectory is reduced to the counts before it leaves the worker)."""
    result = run_one(layout, config, seed, record=True)
    human = (row["state"]["agents"][0] for row in result.trajectory or [])
    poses = Counter(((int(a["pos"][0]), int(a["pos"][1])), (int(a["facing"][0]), int(a["facing"][1]))) for a in human)
    result.trajectory = None
    return result, dict(poses)


@dataclass(frozen=True)
class KitchenPoint:
    layout: str
    generator_seed: int
    observability: float  # weighted by the human's visits in baseline episodes
    observability_floor: float  # unweighted over the floor
    seen: float  # seen_share: weighted by the human's (tile, facing) in baseline episodes
    advantage: dict[str, float]  # measure -> mean over seeds of baseline - fov_aware
    means: dict[str, dict[str, float]]  # planner -> measure -> mean over seeds

    def to_json(self) -> dict[str, Any]:
        return {
            "layout": self.layout,
            "generator_seed": self.generator_seed,
            "observability": self.observability,
            "observability_floor": self.observability_floor,
            "seen_share": self.seen,
            "advantage": self.advantage,
            "means": self.means,
        }


@dataclass(frozen=True)
class Fit:
    """OLS of one measure's advantage on observability, over kitchens."""

    measure: str
    n: int
    slope: float
    slope_ci: tuple[float, float]
    slope_p: float
    intercept: float
    r2: float

    def to_json(self) -> dict[str, Any]:
        return {
            "n": self.n,
            "slope": self.slope,
            "slope_ci95": list(self.slope_ci),
            "slope_p": self.slope_p,
            "intercept": self.intercept,
            "r2": self.r2,
        }


def fit(x: Sequence[float], y: Sequence[float], measure: str = "") -> Fit:
    if len(x) < 3:
        raise ValueError(f"a fit needs at least 3 kitchens, got {len(x)}")
    ys = np.asarray(y, dtype=float)
    if np.ptp(ys) == 0:  # the same advantage everywhere (e.g. no interruptions at all): no slope
        return Fit(measure, len(x), 0.0, (0.0, 0.0), 1.0, float(ys[0]), 0.0)
    model = sm.OLS(ys, sm.add_constant(np.asarray(x, dtype=float))).fit()
    lo, hi = model.conf_int(0.05)[1]
    return Fit(
        measure=measure,
        n=len(x),
        slope=float(model.params[1]),
        slope_ci=(float(lo), float(hi)),
        slope_p=float(model.pvalues[1]),
        intercept=float(model.params[0]),
        r2=float(model.rsquared),
    )


def band(
    x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray, grid: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fitted line on `grid` and its 95 % confidence band (of the mean), for the plot."""
    model = sm.OLS(np.asarray(y, dtype=float), sm.add_constant(np.asarray(x, dtype=float))).fit()
    pred = model.get_prediction(sm.add_constant(grid, has_constant="add")).summary_frame(alpha=0.05)
    return (
        pred["mean"].to_numpy(),
        pred["mean_ci_lower"].to_numpy(),
        pred["mean_ci_upper"].to_numpy(),
    )


@dataclass(frozen=True)
class Study:
    kitchens: list[KitchenPoint]
    fits: dict[str, Fit]  # advantage ~ observability (the static score)
    fits_seen: dict[str, Fit]  # advantage ~ seen_share
    runs: int

    def to_json(self) -> dict[str, Any]:
        return {
            "kitchen_seeds": [k.generator_seed for k in self.kitchens],
            "episode_seeds": list(range(self.runs)),
            "fits": {m: f.to_json() for m, f in self.fits.items()},
            "fits_seen_share": {m: f.to_json() for m, f in self.fits_seen.items()},
            "kitchens": [k.to_json() for k in self.kitchens],
        }


def _mean(results: Sequence[EpisodeResult], measure: str) -> float:
    return float(np.mean([float(getattr(r, measure)) for r in results]))


def observability_study(
    kitchens: int,
    runs: int = 3,
    *,
    kitchen_seed0: int = KITCHEN_SEED0,
    params: Mapping[str, Any] | None = None,
    fov_planner: str = "fov_aware",
    horizon: int | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[Any], None] | None = None,
) -> Study:
    """`kitchens` generated kitchens (generator seeds kitchen_seed0 …), `runs` episode seeds each;
    `horizon` caps the episodes (None: each kitchen's own; short ones for tests)."""
    if kitchens < 3:
        raise ValueError(f"need at least 3 kitchens for a fit, got {kitchens}")
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    if kitchen_seed0 < 0:
        raise ValueError(f"kitchen seeds must be non-negative, got {kitchen_seed0}")
    layouts = [generate_layout(s) for s in range(kitchen_seed0, kitchen_seed0 + kitchens)]
    fov_cfg = make_config(fov_planner, params, horizon=horizon)
    base_cfg = make_config("baseline", params, horizon=horizon)
    # Both planners' episodes in one sweep (episode_jobs checks the planners before anything runs).
    jobs = episode_jobs(layouts, fov_cfg, runs, 0) + episode_jobs(layouts, base_cfg, runs, 0)
    out = map_ordered(episode_visits, jobs, workers=workers, scheduler=scheduler, progress=progress)
    fov_runs, base_out = [r for r, _ in out[: len(out) // 2]], out[len(out) // 2 :]
    points = []
    for i, lay in enumerate(layouts):
        fov = fov_runs[i * runs : (i + 1) * runs]
        base = [r for r, _ in base_out[i * runs : (i + 1) * runs]]
        poses: Counter[Pose] = Counter()
        for _, v in base_out[i * runs : (i + 1) * runs]:
            poses.update(v)
        visits: Counter[Pos] = Counter()
        for (pos, _), n in poses.items():
            visits[pos] += n
        by_seed = {r.seed: r for r in base}
        adv = {
            m: float(np.mean([float(getattr(by_seed[f.seed], m)) - float(getattr(f, m)) for f in fov]))
            for m in MEASURES
        }
        points.append(
            KitchenPoint(
                layout=lay.name,
                generator_seed=kitchen_seed0 + i,
                observability=observability(lay, visits),
                observability_floor=observability(lay),
                seen=seen_share(lay, poses),
                advantage=adv,
                means={
                    "fov_aware": {m: _mean(fov, m) for m in MEASURES},
                    "baseline": {m: _mean(base, m) for m in MEASURES},
                },
            )
        )
    x = [p.observability for p in points]
    fits = {m: fit(x, [p.advantage[m] for p in points], m) for m in MEASURES}
    x_seen = [p.seen for p in points]
    fits_seen = {m: fit(x_seen, [p.advantage[m] for p in points], m) for m in MEASURES}
    return Study(points, fits, fits_seen, runs)


def _fit_table(study: Study, fits: dict[str, Fit]) -> list[str]:
    header = ("measure", "mean advantage", "kitchens better/worse", "slope", "95% CI", "p", "R²")
    rows = []
    for m, f in fits.items():
        adv = np.array([k.advantage[m] for k in study.kitchens])
        rows.append(
            (
                m,
                f"{adv.mean():+.3f}",
                f"{int((adv > 0).sum())}/{int((adv < 0).sum())}",
                f"{f.slope:+.3f}",
                f"[{f.slope_ci[0]:+.3f}, {f.slope_ci[1]:+.3f}]",
                f"{f.slope_p:.2g}",
                f"{f.r2:.3f}",
            )
        )
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    table = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *rows)]
    table.insert(1, "  ".join("-" * w for w in widths))
    return table


def _describe(name: str, values: Sequence[float]) -> str:
    v = np.asarray(values, dtype=float)
    sd = v.std(ddof=1) if v.size > 1 else 0.0
    return f"{name}: mean {v.mean():.3f}, sd {sd:.3f}, range {v.min():.3f}–{v.max():.3f}"


def format_study(study: Study) -> str:
    ks = study.kitchens
    lines = [
        f"{len(ks)} generated kitchens (generator seeds {ks[0].generator_seed}–{ks[-1].generator_seed}), "
        f"episode seeds 0–{study.runs - 1} each, both planners",
        _describe("observability (static, visit-weighted)", [k.observability for k in ks]),
        _describe("observability (static, floor average)", [k.observability_floor for k in ks]),
        _describe("seen share (the human's own tile and facing)", [k.seen for k in ks]),
        "",
        "advantage = baseline − fov_aware per seed, mean per kitchen (positive: FOV-aware better)",
        "",
        "advantage ~ observability (static, visit-weighted):",
        *_fit_table(study, study.fits),
        "",
        "advantage ~ seen share:",
        *_fit_table(study, study.fits_seen),
    ]
    return "\n".join(lines)
