"""`steakhouse experiment behaviours [--seeds N] [--seed S] [--json]`: the paper's four scripted
behaviours (sim/behaviours.py) as rates over seeds, fov_aware against baseline, with Fisher's
exact test. JSON: {SCENARIO: {"fov_aware": rate, "baseline": rate, "p": p, "n": N}}."""

from __future__ import annotations

import argparse
import json
import sys

from steakhouse.cli.experiments.common import add_sweep_options, positive_int
from steakhouse.cli.simulate import _emit, parse_param


def register(sub: argparse._SubParsersAction) -> None:
    b = sub.add_parser(
        "behaviours",
        help="the paper's scripted behaviours (Figs. 3-5, stay in view) as rates over seeds",
        description="Each scripted situation over N seeds with both planners: how often the behaviour appears.",
    )
    b.add_argument("--seeds", type=positive_int, default=20, help="seeds per scenario and planner (default 20)")
    b.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    b.add_argument(
        "--fov-planner",
        default="fov_aware",
        metavar="NAME",
        help="the FOV-aware side (default fov_aware; e.g. fov_aware_kbcost, the KB-gap-cost extension)",
    )
    b.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter for both planners (repeatable)",
    )
    b.add_argument("--scenario", action="append", default=[], metavar="NAME", help="only these scenarios (repeatable)")
    add_sweep_options(b)
    b.add_argument("--json", action="store_true", help="JSON: rates, p and n per scenario")
    b.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from steakhouse.sim.behaviours import SCENARIO_NAMES, behaviour_rates, format_rates, format_waiting

    if args.seed < 0:
        print("steakhouse experiment: error: seed must be non-negative", file=sys.stderr)
        return 2
    unknown = [n for n in args.scenario if n not in SCENARIO_NAMES]
    if unknown:
        print(
            f"steakhouse experiment: error: unknown scenario {unknown[0]!r}; known: {', '.join(SCENARIO_NAMES)}",
            file=sys.stderr,
        )
        return 2
    planners = (args.fov_planner, "baseline")
    try:
        rates = behaviour_rates(
            args.seeds,
            args.seed,
            names=args.scenario or SCENARIO_NAMES,
            planners=planners,
            params=dict(args.param),
            workers=args.workers,
            scheduler=args.scheduler,
        )
    except KeyError as exc:
        print(f"steakhouse experiment: error: {exc.args[0]}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"steakhouse experiment: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        return _emit(json.dumps({r.scenario: r.to_json(planners) for r in rates}, indent=2))
    text = format_rates(rates, planners)
    if "wait_for_steak" in (args.scenario or SCENARIO_NAMES):
        text += "\n\n" + format_waiting()
    return _emit(text)
