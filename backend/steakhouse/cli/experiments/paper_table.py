"""`steakhouse experiment paper-table [--runs N] [--seed S] [--layouts SET] [--json]`: the paper's
simulation table (fov_aware vs baseline, paired by seed, on the six sim-set layouts by default):
timesteps, actions, KB gap and interruptions per layout and overall, each with its paired test."""

from __future__ import annotations

import argparse
import json
import sys
import time

from steakhouse.cli.experiments.common import add_human_options, add_sweep_options, human_from_args, progress_bar
from steakhouse.cli.params import parse_param
from steakhouse.cli.simulate import _emit, _positive_int


def register(sub: argparse._SubParsersAction) -> None:
    t = sub.add_parser(
        "paper-table",
        help="fov_aware vs baseline on the simulation set, paired by seed",
        description="The paper's simulation table: both planners on the same layouts and seeds.",
    )
    t.add_argument("--runs", type=_positive_int, default=10, help="episodes per layout and planner (default 10)")
    t.add_argument("--seed", type=int, default=0, help="seed of the first run (default 0)")
    add_sweep_options(t)
    add_human_options(t)
    t.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter for both planners (repeatable)",
    )
    t.add_argument(
        "--layouts",
        default="sim",
        metavar="SET",
        help=(
            "sim (the simulation set, default), others (the original maps outside it), all, or "
            "generated:N (N generated kitchens, seeds 0..N-1, that no planner was tuned on)"
        ),
    )
    t.add_argument("--json", action="store_true", help="JSON with every episode")
    t.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from steakhouse.sim.experiment import PLANNERS, format_paired, layout_set, paper_table
    from steakhouse.sim.runner import format_table

    if args.seed < 0:
        print("steakhouse experiment: error: seed must be non-negative", file=sys.stderr)
        return 2
    try:
        layouts = layout_set(args.layouts)
    except ValueError as exc:
        print(f"steakhouse experiment: error: {exc}", file=sys.stderr)
        return 2
    try:
        human = human_from_args(args)
        with progress_bar(len(layouts) * args.runs * len(PLANNERS)) as progress:
            table = paper_table(
                layouts,
                args.runs,
                args.seed,
                params=dict(args.param),
                clock=time.perf_counter,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=progress,
                human=human,
            )
    except (KeyError, ValueError) as exc:
        print(f"steakhouse experiment: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        return _emit(json.dumps(table.to_json(), indent=2))
    tables = [format_table(table.per_layout + table.overall), "", format_paired(table)]
    return _emit("\n".join([*tables, "", f"simulated human: {human.label}"]))
