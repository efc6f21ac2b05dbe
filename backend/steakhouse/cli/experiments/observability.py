"""`steakhouse experiment observability --kitchens N [--runs R] [--json] [--plot BASE]`: does the
FOV-aware advantage shrink where the human sees most of the kitchen anyway (sim/observability.py)?
Per generated kitchen a static observability score and the advantage on each measure, then a
linear fit over kitchens; `--plot` writes BASE.png and BASE.svg (scatter, fitted line, 95 % band)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from steakhouse.cli.experiments.common import add_sweep_options, positive_int, progress_bar
from steakhouse.cli.simulate import _emit, parse_param


def register(sub: argparse._SubParsersAction) -> None:
    o = sub.add_parser(
        "observability",
        help="FOV-aware advantage against a kitchen's observability, on generated kitchens",
        description=(
            "Generated kitchens (generator seeds 2000, 2001, ...): a static observability score per kitchen, "
            "the paired FOV-aware advantage on timesteps, KB gap and interruptions, and a linear fit."
        ),
    )
    o.add_argument("--kitchens", type=positive_int, required=True, help="number of generated kitchens (at least 3)")
    o.add_argument("--runs", type=positive_int, default=3, help="episode seeds per kitchen, 0..R-1 (default 3)")
    o.add_argument("--kitchen-seed", type=int, default=2000, help="generator seed of the first kitchen (default 2000)")
    o.add_argument("--fov-planner", default="fov_aware", metavar="NAME", help="the FOV-aware side (default fov_aware)")
    o.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter for both planners (repeatable)",
    )
    o.add_argument(
        "--plot", type=Path, default=None, metavar="BASE", help="write the scatter plot to BASE.png and BASE.svg"
    )
    add_sweep_options(o)
    o.add_argument("--json", action="store_true", help="JSON: the fits and every kitchen")
    o.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from steakhouse.sim.observability import format_study, observability_study

    try:
        with progress_bar(2 * args.kitchens * args.runs) as progress:
            study = observability_study(
                args.kitchens,
                args.runs,
                kitchen_seed0=args.kitchen_seed,
                params=dict(args.param),
                fov_planner=args.fov_planner,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=progress,
            )
    except KeyError as exc:
        print(f"steakhouse experiment: error: {exc.args[0]}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"steakhouse experiment: error: {exc}", file=sys.stderr)
        return 2
    if args.plot is not None:
        from steakhouse.analysis.regression_plot import write_observability_plot

        for path in write_observability_plot(study, args.plot):
            print(f"steakhouse experiment: wrote {path}", file=sys.stderr)
    if args.json:
        return _emit(json.dumps(study.to_json(), indent=2))
    return _emit(format_study(study))
