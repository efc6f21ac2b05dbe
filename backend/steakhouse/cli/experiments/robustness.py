"""`steakhouse experiment robustness [--runs N] [--workers N] [--json] [--plot STEM]`: both planners
against simulated humans that are not the robot's model, level by level, on held-out kitchens
(sim/robustness.py says which and how; analysis/robustness_plot.py draws the figure)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from steakhouse.cli.experiments.common import add_sweep_options, positive_int, progress_bar
from steakhouse.cli.params import parse_param
from steakhouse.cli.simulate import _emit


def register(sub: argparse._SubParsersAction) -> None:
    t = sub.add_parser(
        "robustness",
        help="fov_aware vs baseline against human models that are not the robot's, on held-out kitchens",
        description="How wrong can the robot's model of the human be before FOV-awareness stops paying?",
    )
    t.add_argument("--runs", type=positive_int, default=5, help="episode seeds per kitchen and level (default 5)")
    t.add_argument(
        "--kitchens",
        type=positive_int,
        default=None,
        metavar="K",
        help="only the first K held-out kitchens (default: all 13; for quick looks)",
    )
    t.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="NAME",
        help="only this human model's sweeps (repeatable; default: every model)",
    )
    t.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter for both planners (repeatable)",
    )
    t.add_argument("--plot", type=Path, default=None, metavar="STEM", help="also write STEM.png and STEM.svg")
    add_sweep_options(t)
    t.add_argument("--json", action="store_true", help='JSON {"rows": [...]} instead of the table')
    t.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from steakhouse.sim.robustness import (
        PLANNERS,
        SWEEPS,
        format_rows,
        heldout_kitchens,
        levels,
        robustness,
        sweep_by_name,
    )

    try:
        sweeps = sweep_by_name(args.model) if args.model else list(SWEEPS)
        kitchens = heldout_kitchens()[: args.kitchens]
        total = len(levels(sweeps)) * len(PLANNERS) * len(kitchens) * args.runs
        with progress_bar(total) as bar:
            data = robustness(
                args.runs,
                sweeps=sweeps,
                kitchens=kitchens,
                params=dict(args.param),
                workers=args.workers,
                scheduler=args.scheduler,
                progress=bar,
            )
    except (KeyError, ValueError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"steakhouse experiment: error: {message}", file=sys.stderr)
        return 2
    if args.plot is not None:
        from steakhouse.analysis.robustness_plot import write_robustness_plot

        write_robustness_plot(data, args.plot)
    if args.json:
        return _emit(json.dumps(data, indent=2))
    return _emit(format_rows(data))
