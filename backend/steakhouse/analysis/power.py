"""Power by simulation: simulated studies resampled from a pool of episodes, each analysed with
the study's own repeated-measures ANOVA.

The pool (bots/power.py) holds episodes per design cell and per participant trait level. One
simulated study of n participants: each participant draws its trait level once (uniformly), then
one episode per cell from that level's episodes of the cell (with replacement), so its cells
share its trait. The study is analysed by `analysis.run` exactly as a real trials.csv would be;
an effect counts as found when its p (Greenhouse–Geisser p for main effects and interactions,
uncorrected paired-t p for the simple effects, as the paper reports them) is below alpha. Power
is the share of K simulated studies that found it, with a Wilson 95 % interval for that share.

This is the power under the model of the human (and the pool's finite number of episodes), not
under people: how people differ from each other and from one trial to the next is what a real
pilot measures.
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
Pool = Mapping[Cell, Mapping[int, Sequence[Mapping[str, Any]]]]  # cell -> trait level -> measures

CAVEAT = (
    "Power under the model of the human (bots/mind.py model participants, resampled from a finite "
    "pool of episodes), not under people: it says whether the study as configured can show an "
    "effect the model produces, not whether people will produce it."
)


def wilson(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval for a proportion (95 % by default)."""
    if trials <= 0:
        raise ValueError("no trials")
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def simulated_study(
    pool: Pool, factors: Sequence[str], dvs: Sequence[str], n: int, rng: np.random.Generator
) -> pd.DataFrame:
    """One simulated study's trials table: n participants × every cell, one row each."""
    cells = sorted(pool)
    levels = sorted(set.intersection(*(set(pool[c]) for c in cells)))
    if not levels:
        raise ValueError("the pool has no trait level that every cell holds")
    rows: list[dict[str, Any]] = []
    for i in range(n):
        level = levels[int(rng.integers(len(levels)))]  # the participant's trait, drawn once
        for cell in cells:
            episodes = pool[cell][level]
            measures = episodes[int(rng.integers(len(episodes)))]
            rows.append(
                {"participant_id": f"s{i}", **dict(zip(factors, cell, strict=True)), **{dv: measures[dv] for dv in dvs}}
            )
    return pd.DataFrame(rows)


def study_p_values(frame: pd.DataFrame, factors: Sequence[str], dvs: Sequence[str]) -> dict[str, float | None]:
    """p of every effect and simple effect of one study, keyed "<dv> <effect>"."""
    spec = AnalysisSpec(dvs=list(dvs), within=list(factors))
    out: dict[str, float | None] = {}
    for dv, result in run(frame, spec).results.items():
        for name, effect in result.effects.items():
            out[f"{dv} {name}"] = effect.p_gg if effect.p_gg is not None else effect.p
        for s in result.simple_effects:
            out[f"{dv} {s.factor} | {s.by}={s.by_level}"] = s.p
    return out


@dataclass
class PowerResult:
    sims: int
    alpha: float
    ns: list[int]
    found: dict[str, dict[int, int]] = field(default_factory=dict)  # effect -> n -> studies finding it
    failed: dict[int, int] = field(default_factory=dict)  # n -> studies the ANOVA refused

    def power(self, effect: str, n: int) -> tuple[float, tuple[float, float]]:
        k = self.found[effect][n]
        return k / self.sims, wilson(k, self.sims)

    def to_json_dict(self) -> dict[str, Any]:
        """docs/architecture.md: {"effects": {"<dv> <effect>": {"<n>": {"power", "ci"}}}, "sims", "alpha"}."""
        effects: dict[str, dict[str, dict[str, Any]]] = {}
        for effect in self.found:
            effects[effect] = {}
            for n in self.ns:
                p, (lo, hi) = self.power(effect, n)
                effects[effect][str(n)] = {"power": round(p, 4), "ci": [round(lo, 4), round(hi, 4)]}
        return {"effects": effects, "sims": self.sims, "alpha": self.alpha}


def simulate_power(
    pool: Pool,
    factors: Sequence[str],
    dvs: Sequence[str],
    ns: Sequence[int],
    *,
    sims: int,
    alpha: float,
    rng: np.random.Generator,
    progress: Callable[[], None] | None = None,
) -> PowerResult:
    """K simulated studies at each n; `progress` is called after each study."""
    if sims < 1:
        raise ValueError(f"sims must be >= 1, got {sims}")
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    if any(n < 2 for n in ns):
        raise ValueError("every n must be at least 2 (a repeated-measures ANOVA needs two subjects)")
    result = PowerResult(sims=sims, alpha=alpha, ns=list(ns))
    for n in ns:
        result.failed[n] = 0
        for _ in range(sims):
            try:
                ps = study_p_values(simulated_study(pool, factors, dvs, n, rng), factors, dvs)
            except AnalysisInputError:
                result.failed[n] += 1
                ps = {}
            for effect, p in ps.items():
                counts = result.found.setdefault(effect, {m: 0 for m in ns})
                counts[n] += p is not None and p < alpha
            if progress:
                progress()
    return result


def format_power_table(result: PowerResult) -> str:
    """effect × n → power [95 % CI], as plain text."""
    header = ["effect", *(f"n = {n}" for n in result.ns)]
    body = []
    for effect in result.found:
        cells = []
        for n in result.ns:
            p, (lo, hi) = result.power(effect, n)
            cells.append(f"{p:.2f} [{lo:.2f}, {hi:.2f}]")
        body.append([effect, *cells])
    widths = [max(len(row[i]) for row in (header, *body)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in (header, *body)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
