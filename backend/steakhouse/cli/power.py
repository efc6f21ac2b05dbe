"""`steakhouse power --study SLUG --n N [N …] --sims K [--alpha A] [--noise X] [--json]`.

The power of each effect of the study's repeated-measures ANOVA (planner, layout, planner ×
layout, and the simple effects of planner within each layout) on its dependent variables, at
each n, from K simulated studies. Fast path, no server: model participants play every condition
headless with the study's own trial parameters (bots/power.py, on every core), and the
episodes are resampled into simulated studies with each participant's trait carried across its
trials (analysis/power.py; both docstrings say how). This is power under the model of the human,
not under people; the output says so.

Exit codes: 0 done; 1 the study cannot be simulated; 2 bad usage.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from steakhouse.cli.experiments.common import add_scheduler_option, positive_int, progress_bar

if TYPE_CHECKING:
    from steakhouse.bots.power import PowerDesign
    from steakhouse.study.config import StudyConfig


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "power",
        help="power of the study's ANOVA effects at each n, by simulated studies of model participants",
        description=(
            "Power of each effect of the study's ANOVA at each n, from K simulated studies of model "
            "participants played headless (power under the model of the human, not under people)."
        ),
    )
    parser.add_argument("--study", required=True, help="study slug")
    parser.add_argument("--n", type=int, nargs="+", required=True, metavar="N", help="participants per study")
    parser.add_argument("--sims", type=int, required=True, metavar="K", help="simulated studies per n")
    parser.add_argument("--alpha", type=float, default=0.05, help="significance level (default 0.05)")
    parser.add_argument("--noise", type=float, default=0.1, help="mean chance of a random or late pick (default 0.1)")
    parser.add_argument(
        "--per-level",
        type=int,
        default=8,
        help="episodes per condition and trait level in the pool (default 8: 48 per condition)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the episodes and the resampling (default 0)")
    parser.add_argument(
        "--workers", type=positive_int, default=None, help="local processes, a Dask cluster (default: every core)"
    )
    add_scheduler_option(parser)
    parser.add_argument("--studies-dir", type=Path, default=None, help="study configs (default the repo's studies/)")
    parser.add_argument("--json", action="store_true", help="JSON on stdout")
    parser.set_defaults(func=run)


def design_of(config: StudyConfig, noise: float) -> PowerDesign:
    """The study's measured conditions with their trial parameters, as the server would run them."""
    from steakhouse.bots.power import Condition, PowerDesign, trial_ticks
    from steakhouse.domain.layout import resolve_layout

    conditions = []
    for cond in config.conditions:
        layout = resolve_layout(cond.layout)
        params = config.planner_params(cond.planner)
        ticks = trial_ticks(config.horizon or layout.horizon, config.time_limit_s, config.tick_hz)
        conditions.append(Condition(cond.planner, layout, tuple(sorted(params.items())), ticks))
    return PowerDesign(config.slug, tuple(conditions), config.fov_degrees, config.kb_delay, noise)


def _problem(message: str, code: int) -> int:
    print(f"steakhouse power: {message}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from steakhouse.analysis.power import CAVEAT, format_power_table, simulate_power
    from steakhouse.bots.power import build_pool, by_condition
    from steakhouse.cli.study_source import find_study
    from steakhouse.domain.seeding import make_rng
    from steakhouse.server.services.analysis import DEFAULT_DVS, DEFAULT_WITHIN
    from steakhouse.study.errors import StudyError

    if args.sims < 1 or any(n < 2 for n in args.n):
        return _problem("--sims must be >= 1 and every --n >= 2", 2)
    if not 0 < args.alpha < 1 or not 0 <= args.noise <= 1 or args.per_level < 1 or args.seed < 0:
        return _problem("--alpha in (0, 1), --noise in [0, 1], --per-level >= 1, --seed >= 0", 2)
    try:
        design = design_of(find_study(args.study, args.studies_dir), args.noise)
    except (StudyError, KeyError, ValueError) as exc:
        return _problem(str(exc), 1)
    workers = args.workers or os.cpu_count() or 1
    ns = sorted(set(args.n))
    start = time.perf_counter()
    levels = len(design.levels)
    episodes = len(design.conditions) * levels * args.per_level
    with progress_bar(episodes, "ep", "episodes") as progress:
        pool = build_pool(
            design,
            per_level=args.per_level,
            seed=args.seed,
            workers=workers,
            scheduler=args.scheduler,
            progress=progress,
        )
    played = time.perf_counter() - start
    with progress_bar(args.sims * len(ns), "study", "simulated studies") as progress:
        result = simulate_power(
            by_condition(pool),
            DEFAULT_WITHIN,
            DEFAULT_DVS,
            ns,
            sims=args.sims,
            alpha=args.alpha,
            rng=make_rng(args.seed, "episode", 1),
            progress=(lambda: progress(None)) if progress else None,
        )
    total = time.perf_counter() - start
    where = args.scheduler or f"{workers} processes"
    timing = (
        f"{episodes} episodes ({len(design.conditions)} conditions × {levels} trait levels × {args.per_level}) "
        f"in {played:.1f} s on {where};  {args.sims * len(ns)} simulated studies; {total:.1f} s in all"
    )
    if args.json:
        body = result.to_json_dict()
        body.update(
            {"study": design.study, "noise": args.noise, "pool": episodes, "seconds": round(total, 1), "note": CAVEAT}
        )
        print(json.dumps(body, indent=2))
    else:
        print(
            f"Power of {design.study} by simulation (alpha = {args.alpha}, {args.sims} studies per n, "
            f"noise {args.noise}); 95 % Wilson intervals."
        )
        print(CAVEAT)
        print()
        print(format_power_table(result))
        if any(result.failed.values()):
            print(f"\nStudies the ANOVA could not analyse (counted as not finding any effect): {result.failed}")
    print(timing, file=sys.stderr)
    return 0
