"""Power by simulation: simulated studies drawn from a pool of simulated participants, each
analysed with the study's own repeated-measures ANOVA, and counted in the study's direction.

The pool (bots/power.py) holds participants, each with its measures in every cell; a simulated
study of n takes n of them (distinct draws, so a study's cells of one subject are one person's),
and is analysed by `analysis.run` exactly as a real trials.csv would be. An effect counts as
found when its p is below alpha (Greenhouse–Geisser p for main effects and interactions,
uncorrected paired-t p for the simple effects, as the paper reports them) *and*, where the study
states a hypothesis (study/config.py `[hypotheses]`), the effect goes the stated way: the
planner effect and its simple effects with `lower` below `than`, the interaction with the
planner effect larger in `larger_in` than in the other layouts. Effects without a hypothesis
(the layout's) count two-sided and are marked so.

The pool is finite, and the power it gives has the pool's sampling error on top of the Monte
Carlo error of K studies. That error is carried into the interval by a bootstrap of the pool:
the K studies at each n are spread over B bootstrap replicates of the pool (P participants drawn
with replacement from the P), the spread of the B replicate powers beyond what their Monte Carlo
error explains estimates the pool's variance, and `ci` widens the Wilson interval by it (`ci_mc`
is the Wilson interval alone, for comparison). The point estimate is the share of all K studies.

`icc` is the intra-class correlation the participant model produces per DV: the share of a
cell-centred measure's variance that lies between participants (one-way ICC(1) over every cell).

This is power under the model of the human, not under people: how people differ from each
other and from one trial to the next is what a real pilot measures.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from steakhouse.analysis.models import AnalysisSpec
from steakhouse.analysis.pipeline import run
from steakhouse.analysis.prepare import AnalysisInputError

Cell = tuple[str, ...]  # levels of the within factors, in factor order
Pool = Sequence[Mapping[Cell, Mapping[str, Any]]]  # participant -> cell -> measures
Z95 = 1.959963984540054

CAVEAT = (
    "Power under the model of the human (simulated participants drawn from the population shown, "
    "resampled from a finite pool whose error the interval carries), not under people: it says "
    "whether the study as configured can show an effect the model produces in the stated "
    "direction, not whether people will produce it."
)


@dataclass(frozen=True)
class Direction:
    """The study's hypotheses as power counts them (study/config.py Hypotheses)."""

    lower: str  # the planner level predicted lower on `dvs`
    than: str
    dvs: tuple[str, ...]
    larger_in: str | None  # the layout where the planner effect is predicted larger
    planner: str = "planner"  # factor names
    layout: str = "layout"

    def describe(self, key: str) -> str:
        """What finding `key` ("<dv> <effect>") requires, in words."""
        dv, _, effect = key.partition(" ")
        if dv in self.dvs:
            if effect == self.planner or effect.startswith(f"{self.planner} | "):
                return f"{self.lower} < {self.than}"
            if effect == f"{self.planner}:{self.layout}" and self.larger_in is not None:
                return f"{self.lower} < {self.than} more in {self.larger_in}"
        return "two-sided"


def wilson(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a proportion (95 % by default)."""
    if trials <= 0:
        raise ValueError("no trials")
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def study_frame(pool: Pool, members: Sequence[int], factors: Sequence[str], dvs: Sequence[str]) -> pd.DataFrame:
    """One simulated study's trials table: the pool participants `members` (subject j is the
    j-th member, so a participant drawn twice from a bootstrap replicate is two subjects)."""
    rows: list[dict[str, Any]] = []
    for j, i in enumerate(members):
        for cell, measures in sorted(pool[i].items()):
            rows.append(
                {"participant_id": f"s{j}", **dict(zip(factors, cell, strict=True)), **{dv: measures[dv] for dv in dvs}}
            )
    return pd.DataFrame(rows)


def _planner_effects(frame: pd.DataFrame, dv: str, d: Direction) -> tuple[float, dict[str, float]]:
    """(mean of lower - than over layouts, lower - than per layout) of one study."""
    means = frame.groupby([d.planner, d.layout])[dv].mean()
    layouts = sorted(frame[d.layout].unique())
    per = {lay: float(means[(d.lower, lay)] - means[(d.than, lay)]) for lay in layouts}
    return float(np.mean(list(per.values()))), per


def study_outcomes(
    frame: pd.DataFrame, factors: Sequence[str], dvs: Sequence[str], alpha: float, direction: Direction | None
) -> dict[str, bool]:
    """Whether each effect and simple effect of one study was found (p < alpha, and in the
    stated direction where there is one), keyed "<dv> <effect>"."""
    spec = AnalysisSpec(dvs=list(dvs), within=list(factors))
    out: dict[str, bool] = {}
    for dv, result in run(frame, spec).results.items():
        signs: tuple[float, dict[str, float]] | None = None
        directed = direction is not None and dv in direction.dvs
        if directed and direction is not None:
            signs = _planner_effects(frame, dv, direction)
        for name, effect in result.effects.items():
            p = effect.p_gg if effect.p_gg is not None else effect.p
            found = p is not None and p < alpha
            if found and signs is not None and direction is not None:
                if name == direction.planner:
                    found = signs[0] < 0
                elif name == f"{direction.planner}:{direction.layout}" and direction.larger_in is not None:
                    inside = signs[1][direction.larger_in]
                    others = [v for k, v in signs[1].items() if k != direction.larger_in]
                    found = inside < float(np.mean(others))  # more negative: a larger reduction there
            out[f"{dv} {name}"] = found
        for s in result.simple_effects:
            found = s.p is not None and s.p < alpha
            if found and signs is not None and direction is not None and s.factor == direction.planner:
                found = signs[1][s.by_level] < 0
            out[f"{dv} {s.factor} | {s.by}={s.by_level}"] = found
    return out


@dataclass
class PowerResult:
    sims: int
    alpha: float
    ns: list[int]
    replicates: int
    found: dict[str, dict[int, list[int]]] = field(default_factory=dict)  # effect -> n -> found per replicate
    studies: dict[int, list[int]] = field(default_factory=dict)  # n -> studies per replicate
    failed: dict[int, int] = field(default_factory=dict)  # n -> studies the ANOVA refused
    directions: dict[str, str] = field(default_factory=dict)  # effect -> what finding it requires
    icc: dict[str, float | None] = field(default_factory=dict)

    def power(self, effect: str, n: int) -> tuple[float, tuple[float, float], tuple[float, float]]:
        """(share found, 95 % interval with the pool's error, Monte Carlo (Wilson) interval)."""
        per, m = np.asarray(self.found[effect][n], float), np.asarray(self.studies[n], float)
        k, total = int(per.sum()), int(m.sum())
        p = k / total
        lo, hi = wilson(k, total)
        pool_var = 0.0
        if len(m) > 1:
            shares = per / m
            # Replicate shares vary by the pool's error plus their own Monte Carlo error.
            pool_var = max(0.0, float(np.var(shares, ddof=1)) - float(np.mean(p * (1 - p) / m)))
        widen = Z95 * math.sqrt(pool_var)
        carried = (max(0.0, p - math.hypot(p - lo, widen)), min(1.0, p + math.hypot(hi - p, widen)))
        return p, carried, (lo, hi)

    def to_json_dict(self) -> dict[str, Any]:
        """DESIGN.md: {"effects": {"<dv> <effect>": {"<n>": {"power", "ci"}}}, "sims", "alpha"},
        plus each n's `ci_mc`, the `directions` counted and the model's `icc`."""
        effects: dict[str, dict[str, dict[str, Any]]] = {}
        for effect in self.found:
            effects[effect] = {}
            for n in self.ns:
                p, (lo, hi), (mlo, mhi) = self.power(effect, n)
                effects[effect][str(n)] = {
                    "power": round(p, 4),
                    "ci": [round(lo, 4), round(hi, 4)],
                    "ci_mc": [round(mlo, 4), round(mhi, 4)],
                }
        return {
            "effects": effects,
            "sims": self.sims,
            "alpha": self.alpha,
            "replicates": self.replicates,
            "directions": self.directions,
            "icc": {dv: None if v is None else round(v, 4) for dv, v in self.icc.items()},
            "failed": {str(n): k for n, k in self.failed.items()},
        }

    def mean_widening(self) -> float:
        """How much wider the pool-carried intervals are than the Monte Carlo ones, on average."""
        ratios = []
        for effect in self.found:
            for n in self.ns:
                _, (lo, hi), (mlo, mhi) = self.power(effect, n)
                if mhi > mlo:
                    ratios.append((hi - lo) / (mhi - mlo))
        return float(np.mean(ratios)) if ratios else 1.0


def icc1(pool: Pool, dv: str) -> float | None:
    """One-way ICC(1) of a DV over participants, after removing each cell's mean."""
    cells = sorted(set.intersection(*(set(p) for p in pool)))
    if len(pool) < 2 or not cells:
        return None
    y = np.array([[float(p[c][dv]) for c in cells] for p in pool])
    y = y - y.mean(axis=0)
    n, k = y.shape
    if k < 2:
        return None
    msb = k * float(((y.mean(axis=1) - y.mean()) ** 2).sum()) / (n - 1)
    msw = float(((y - y.mean(axis=1, keepdims=True)) ** 2).sum()) / (n * (k - 1))
    denominator = msb + (k - 1) * msw
    return None if denominator <= 0 else (msb - msw) / denominator


def simulate_power(
    pool: Pool,
    factors: Sequence[str],
    dvs: Sequence[str],
    ns: Sequence[int],
    *,
    sims: int,
    alpha: float,
    rng: np.random.Generator,
    direction: Direction | None = None,
    replicates: int = 20,
    progress: Callable[[], None] | None = None,
) -> PowerResult:
    """K simulated studies at each n, over `replicates` bootstrap replicates of the pool;
    `progress` is called after each study."""
    if sims < 1:
        raise ValueError(f"sims must be >= 1, got {sims}")
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    if any(n < 2 for n in ns):
        raise ValueError("every n must be at least 2 (a repeated-measures ANOVA needs two subjects)")
    size = len(pool)
    if any(n > size for n in ns):
        raise ValueError(f"every n must be at most the pool's {size} participants (a larger --pool)")
    reps = max(1, min(replicates, sims))
    result = PowerResult(sims=sims, alpha=alpha, ns=list(ns), replicates=reps)
    result.icc = {dv: icc1(pool, dv) for dv in dvs}
    per_rep = [sims // reps + (b < sims % reps) for b in range(reps)]
    for n in ns:
        result.failed[n] = 0
        result.studies[n] = per_rep
        for b, count in enumerate(per_rep):
            replicate = rng.integers(size, size=size) if reps > 1 else np.arange(size)
            for _ in range(count):
                members = [int(replicate[j]) for j in rng.choice(size, size=n, replace=False)]
                try:
                    found = study_outcomes(study_frame(pool, members, factors, dvs), factors, dvs, alpha, direction)
                except AnalysisInputError:
                    result.failed[n] += 1
                    found = {}
                for effect, hit in found.items():
                    counts = result.found.setdefault(effect, {m: [0] * reps for m in ns})
                    counts[n][b] += hit
                    if direction is not None:
                        result.directions[effect] = direction.describe(effect)
                if progress:
                    progress()
    return result


def format_power_table(result: PowerResult) -> str:
    """effect × n → power [95 % CI with the pool's error], with the direction counted."""
    header = ["effect", "counted if", *(f"n = {n}" for n in result.ns)]
    body = []
    for effect in result.found:
        cells = []
        for n in result.ns:
            p, (lo, hi), _ = result.power(effect, n)
            cells.append(f"{p:.2f} [{lo:.2f}, {hi:.2f}]")
        body.append([effect, result.directions.get(effect, "two-sided"), *cells])
    widths = [max(len(row[i]) for row in (header, *body)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in (header, *body)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
