"""The fixed evaluation protocol (`steakhouse experiment evaluate`): the FOV-aware planner against
the baseline on the kitchens and seeds of experiments/protocol.toml, paired by (set, kitchen, seed).

The protocol names sets of kitchens (layouts by name, generated kitchens by generator seed) with
the episode seeds each plays, and splits made of sets: `dev`, where every parameter is chosen,
and `heldout`, which is only reported; `all` is both. Both planners play the same seeds against
the same simulated human, so each (set, kitchen, seed) is one paired difference.

For each set of the split, and pooled over them, and for each measure of `MEASURES` (lower is
better for all four): both means, the paired difference of the means in % of the baseline's, the
Wilcoxon signed-rank and the paired-t p (scipy; None where a test is undefined: fewer than two
pairs, no pair that differs, or for the t-test a constant difference), wins/losses/ties (pairs
where the FOV-aware planner is lower / higher / equal), and `kitchens_worse`: the kitchens whose
mean paired difference is positive (FOV-aware worse there). Pooled, a kitchen is a layout name:
a layout in two sets of the split counts once, over all its pairs.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from steakhouse.agents.humans import GREEDY, HumanSpec
from steakhouse.domain.layout import Layout, available_layouts, generate_layout
from steakhouse.repo import REPO_ROOT
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.runner import episode_jobs, make_config, map_ordered, run_one

PROTOCOL = REPO_ROOT / "experiments" / "protocol.toml"
MEASURES = ("timesteps", "actions", "kb_gap_mean", "interruptions")
SPLITS = ("dev", "heldout", "all")


# --- the protocol --------------------------------------------------------------------------------


@dataclass(frozen=True)
class EvalSet:
    """Kitchens (layouts by name, then generated kitchens by generator seed) and the episode seeds
    seed … seed+runs-1 that each of them plays."""

    name: str
    layout_names: tuple[str, ...]
    generator_seeds: tuple[int, ...]
    seed: int
    runs: int

    def kitchens(self) -> list[Layout]:
        found = available_layouts()
        return [found[n] for n in self.layout_names] + [generate_layout(s) for s in self.generator_seeds]


@dataclass(frozen=True)
class Protocol:
    splits: dict[str, tuple[str, ...]]  # split -> set names
    sets: dict[str, EvalSet]

    def split_sets(self, split: str) -> list[EvalSet]:
        """The sets of `split`, in protocol order; `all` is every split's sets, each once."""
        if split == "all":
            names = list(dict.fromkeys(n for names in self.splits.values() for n in names))
        elif split in self.splits:
            names = list(self.splits[split])
        else:
            raise ValueError(f"split must be one of {', '.join([*self.splits, 'all'])}, got {split!r}")
        return [self.sets[n] for n in names]


def _seed_range(table: Any, where: str) -> tuple[int, int]:
    if not isinstance(table, dict) or set(table) != {"start", "count"}:
        raise ValueError(f"{where} must be a table {{ start = S, count = N }}, got {table!r}")
    start, count = table["start"], table["count"]
    if not isinstance(start, int) or not isinstance(count, int) or start < 0 or count < 1:
        raise ValueError(f"{where} needs a non-negative start and a positive count, got {table!r}")
    return start, count


def _parse_set(name: str, spec: Any, known_layouts: set[str]) -> EvalSet:
    where = f"[sets.{name}]"
    if not isinstance(spec, dict):
        raise ValueError(f"{where} must be a table")
    unknown = set(spec) - {"layouts", "generator_seeds", "seeds"}
    if unknown:
        raise ValueError(f"{where}: unknown keys {sorted(unknown)}")
    names = spec.get("layouts", [])
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ValueError(f"{where}.layouts must be a list of layout names")
    missing = [n for n in names if n not in known_layouts]
    if missing:
        raise ValueError(f"{where}: unknown layouts {missing}; known: {', '.join(sorted(known_layouts))}")
    generated: tuple[int, ...] = ()
    if "generator_seeds" in spec:
        g_start, g_count = _seed_range(spec["generator_seeds"], f"{where}.generator_seeds")
        generated = tuple(range(g_start, g_start + g_count))
    if not names and not generated:
        raise ValueError(f"{where} has no kitchens (give layouts and/or generator_seeds)")
    if "seeds" not in spec:
        raise ValueError(f"{where} needs its episode seeds: seeds = {{ start = S, count = N }}")
    start, count = _seed_range(spec["seeds"], f"{where}.seeds")
    return EvalSet(name, tuple(names), generated, start, count)


def load_protocol(path: Path | None = None) -> Protocol:
    """Read and check a protocol file (default: experiments/protocol.toml); ValueError says what
    is wrong with it."""
    path = path or PROTOCOL
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"no protocol file at {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    splits, sets = data.get("splits"), data.get("sets")
    if not isinstance(sets, dict) or not sets:
        raise ValueError(f"{path}: no [sets.NAME] tables")
    if not isinstance(splits, dict) or not {"dev", "heldout"} <= set(splits):
        raise ValueError(f"{path}: [splits] must name the sets of dev and heldout")
    if "all" in splits:
        raise ValueError(f"{path}: 'all' is every split's sets; it cannot be defined")
    known = set(available_layouts())
    parsed = {name: _parse_set(name, spec, known) for name, spec in sets.items()}
    out: dict[str, tuple[str, ...]] = {}
    for split, names in splits.items():
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise ValueError(f"{path}: split {split!r} must be a non-empty list of set names")
        undefined = [n for n in names if n not in parsed]
        if undefined:
            raise ValueError(f"{path}: split {split!r} names undefined sets {undefined}")
        out[split] = tuple(names)
    return Protocol(out, parsed)


# --- statistics ----------------------------------------------------------------------------------


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def compare(fov: Sequence[float], base: Sequence[float]) -> dict[str, Any]:
    """One measure over paired values (lower is better): the means, the difference of the means
    in % of the baseline's, Wilcoxon and paired-t p (None where undefined), wins/losses/ties."""
    a, b = np.asarray(fov, dtype=float), np.asarray(base, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError("paired values must be two sequences of one length")
    diff = a - b
    mean_a = float(a.mean()) if len(a) else math.nan
    mean_b = float(b.mean()) if len(b) else math.nan
    testable = len(diff) >= 2 and bool(np.any(diff != 0))
    wilcoxon_p = t_p = None
    if testable:
        with warnings.catch_warnings():  # scipy's small-sample notes; the p values are what it returns
            warnings.simplefilter("ignore", RuntimeWarning)
            wilcoxon_p = _finite(float(stats.wilcoxon(a, b).pvalue))
            # A constant difference has no variance: the t statistic is infinite and p = 0 says
            # nothing, so the t-test is left undefined there.
            if np.ptp(diff) > 0:
                t_p = _finite(float(stats.ttest_rel(a, b).pvalue))
    return {
        "fov_aware": _finite(mean_a),
        "baseline": _finite(mean_b),
        "diff_pct": _finite(100 * (mean_a - mean_b) / mean_b) if len(b) and mean_b else None,
        "wilcoxon_p": wilcoxon_p,
        "t_p": t_p,
        "wins": int((diff < 0).sum()),
        "losses": int((diff > 0).sum()),
        "ties": int((diff == 0).sum()),
    }


@dataclass(frozen=True)
class Pair:
    set_name: str
    layout: str
    seed: int
    fov_aware: EpisodeResult
    baseline: EpisodeResult

    def values(self, measure: str) -> tuple[float, float]:
        return float(getattr(self.fov_aware, measure)), float(getattr(self.baseline, measure))


def summarise_pairs(pairs: Sequence[Pair]) -> dict[str, Any]:
    """`{"n_pairs", "measures": {MEASURE: compare(...)}, "kitchens_worse": {MEASURE: k}}`, a
    kitchen being a layout name."""
    by_kitchen: dict[str, list[Pair]] = {}
    for p in pairs:
        by_kitchen.setdefault(p.layout, []).append(p)
    measures, worse = {}, {}
    for m in MEASURES:
        vals = [p.values(m) for p in pairs]
        measures[m] = compare([v[0] for v in vals], [v[1] for v in vals])
        worse[m] = sum(
            1 for group in by_kitchen.values() if float(np.mean([a - b for a, b in (p.values(m) for p in group)])) > 0
        )
    return {"n_pairs": len(pairs), "measures": measures, "kitchens_worse": worse}


# --- running -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Evaluation:
    split: str
    planner: str  # the FOV-aware side: "fov_aware", an extension ("fov_aware_kbcost"), a variant_label
    baseline: str
    pairs: dict[str, list[Pair]]  # set name -> its pairs, in protocol order

    def kitchens(self, set_name: str | None = None) -> int:
        pairs = self.pairs[set_name] if set_name else [p for ps in self.pairs.values() for p in ps]
        return len({p.layout for p in pairs})

    def to_json(self) -> dict[str, Any]:
        return {
            "split": self.split,
            "sets": {name: summarise_pairs(ps) for name, ps in self.pairs.items()},
            "pooled": summarise_pairs([p for ps in self.pairs.values() for p in ps]),
        }


def _pair_up(set_name: str, fov: Sequence[EpisodeResult], base: Sequence[EpisodeResult]) -> list[Pair]:
    by_key = {(r.layout, r.seed): r for r in base}
    pairs = []
    for r in fov:
        other = by_key.get((r.layout, r.seed))
        if other is None:  # both planners play the same (layout, seed) jobs: a bug if reached
            raise RuntimeError(f"{set_name}: no baseline episode for {r.layout} seed {r.seed}")
        pairs.append(Pair(set_name, r.layout, r.seed, r, other))
    return pairs


def planned_episodes(protocol: Protocol, split: str, runs: int | None = None) -> int:
    """How many episodes `evaluate` runs (both planners), for a progress bar."""
    sets = protocol.split_sets(split)
    return sum(2 * (len(s.layout_names) + len(s.generator_seeds)) * _runs(s, runs) for s in sets)


def _runs(s: EvalSet, runs: int | None) -> int:
    if runs is not None and runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    return min(runs, s.runs) if runs is not None else s.runs


def evaluate(
    split: str,
    runs: int | None = None,
    *,
    protocol: Protocol | None = None,
    planner: str = "fov_aware",
    baseline: str = "baseline",
    params: dict[str, Any] | None = None,
    human: HumanSpec = GREEDY,
    clock: Callable[[], float] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[EpisodeResult], None] | None = None,
) -> Evaluation:
    """Run `split` of the protocol: each set's kitchens × its first `runs` episode seeds (all of
    them by default), `planner` and `baseline` on the same seeds with the same `params`, against
    the simulated `human` (agents/humans/; the greedy model by default); every
    episode of the split in one sweep (runner.map_ordered: `workers` local processes or the Dask
    cluster at `scheduler`), so no worker idles between sets or planners."""
    (ev,) = evaluate_variants(
        split,
        [(planner, {})],
        runs,
        protocol=protocol,
        baseline=baseline,
        params=params,
        human=human,
        clock=clock,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
    )
    return ev


def variant_label(planner: str, extra: dict[str, Any]) -> str:
    """`fov_aware`, or `fov_aware[stale_subtasks=2]` for a variant with its own parameters."""
    return planner + (f"[{','.join(f'{k}={v}' for k, v in sorted(extra.items()))}]" if extra else "")


def evaluate_variants(
    split: str,
    variants: Sequence[tuple[str, dict[str, Any]]],
    runs: int | None = None,
    *,
    protocol: Protocol | None = None,
    baseline: str = "baseline",
    params: dict[str, Any] | None = None,
    human: HumanSpec = GREEDY,
    clock: Callable[[], float] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[EpisodeResult], None] | None = None,
) -> list[Evaluation]:
    """`evaluate` for several FOV-aware-side variants (planner, its own parameters over `params`)
    against one baseline run (with `params`), all in one sweep: how a parameter is chosen on dev."""
    if not variants:
        raise ValueError("no planner variants to evaluate")
    protocol = protocol or load_protocol()
    sets = protocol.split_sets(split)
    configs = [make_config(baseline, params, human=human)]
    configs += [make_config(name, {**(params or {}), **x}, human=human) for name, x in variants]
    batches = []  # (set, config index, its jobs)
    for s in sets:
        kitchens, n = s.kitchens(), _runs(s, runs)
        batches += [(s.name, i, episode_jobs(kitchens, c, n, s.seed, clock)) for i, c in enumerate(configs)]
    jobs = [j for *_, js in batches for j in js]
    results = iter(map_ordered(run_one, jobs, workers=workers, scheduler=scheduler, progress=progress))
    played: dict[str, list[list[EpisodeResult]]] = {s.name: [[] for _ in configs] for s in sets}
    for name, i, js in batches:
        played[name][i] = [next(results) for _ in js]
    return [
        Evaluation(
            split,
            variant_label(planner, extra),
            baseline,
            {name: _pair_up(name, eps[v + 1], eps[0]) for name, eps in played.items()},
        )
        for v, (planner, extra) in enumerate(variants)
    ]


def planned_variant_episodes(protocol: Protocol, split: str, n_variants: int, runs: int | None = None) -> int:
    """How many episodes `evaluate_variants` runs (the baseline once), for a progress bar."""
    return planned_episodes(protocol, split, runs) // 2 * (1 + n_variants)


# --- text ----------------------------------------------------------------------------------------


def _p(x: float | None) -> str:
    return "-" if x is None else f"{x:.2g}"


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}" if abs(x) < 10 else f"{x:.1f}"


def format_evaluation(ev: Evaluation) -> str:
    """One line per set (and pooled) and measure."""
    data = ev.to_json()
    header = (
        "set",
        "pairs",
        "measure",
        ev.planner,
        ev.baseline,
        "diff %",
        "wins/losses/ties",
        "Wilcoxon p",
        "t-test p",
        "kitchens worse",
    )
    rows = []
    groups = [
        *((name, data["sets"][name], ev.kitchens(name)) for name in ev.pairs),
        ("pooled", data["pooled"], ev.kitchens()),
    ]
    for name, summary, n_kitchens in groups:
        for m in MEASURES:
            s = summary["measures"][m]
            rows.append(
                (
                    name,
                    str(summary["n_pairs"]),
                    m,
                    _num(s["fov_aware"]),
                    _num(s["baseline"]),
                    "-" if s["diff_pct"] is None else f"{s['diff_pct']:+.1f}%",
                    f"{s['wins']}/{s['losses']}/{s['ties']}",
                    _p(s["wilcoxon_p"]),
                    _p(s["t_p"]),
                    f"{summary['kitchens_worse'][m]}/{n_kitchens}",
                )
            )
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *rows)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    title = f"split {ev.split}: {ev.planner} vs {ev.baseline}, paired by (set, kitchen, seed); lower is better"
    return "\n".join([title, "", *lines])


__all__ = [
    "MEASURES",
    "PROTOCOL",
    "SPLITS",
    "EvalSet",
    "Evaluation",
    "Pair",
    "Protocol",
    "compare",
    "evaluate",
    "evaluate_variants",
    "format_evaluation",
    "load_protocol",
    "planned_episodes",
    "planned_variant_episodes",
    "summarise_pairs",
    "variant_label",
]
