"""`steakhouse experiment evaluate --split dev|heldout|all [--runs N] [--workers N] [--json]`: the
FOV-aware planner against the baseline on the fixed protocol (experiments/protocol.toml; the
logic is sim/evaluate.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from steakhouse.cli.experiments.common import (
    add_human_options,
    add_sweep_options,
    human_from_args,
    positive_int,
    progress_bar,
)
from steakhouse.cli.params import parse_param
from steakhouse.cli.simulate import _emit


def register(sub: argparse._SubParsersAction) -> None:
    e = sub.add_parser(
        "evaluate",
        help="the fixed evaluation protocol: fov_aware vs baseline on the dev or held-out split",
        description=(
            "Both planners on the kitchens and seeds of experiments/protocol.toml, paired by seed: per set "
            "and pooled, the means, the paired difference, Wilcoxon and paired-t p, wins/losses/ties and the "
            "kitchens where the FOV-aware planner is worse. Parameters are chosen on dev only."
        ),
    )
    e.add_argument("--split", required=True, choices=("dev", "heldout", "all"), help="which split of the protocol")
    e.add_argument("--runs", type=positive_int, default=None, help="play only the first N episode seeds of every set")
    add_sweep_options(e)
    e.add_argument(
        "--protocol", type=Path, default=None, metavar="PATH", help="protocol file (default experiments/protocol.toml)"
    )
    e.add_argument(
        "--planner",
        default="fov_aware",
        metavar="NAME",
        help="the planner on the FOV-aware side (default fov_aware; e.g. the extension fov_aware_kbcost)",
    )
    e.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter for both planners (repeatable)",
    )
    add_human_options(e)
    e.add_argument("--json", action="store_true", help="JSON: per set and pooled, every measure's statistics")
    e.set_defaults(func=run)


def _error(message: str) -> int:
    print(f"steakhouse experiment evaluate: error: {message}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from steakhouse.sim.evaluate import evaluate, format_evaluation, load_protocol, planned_episodes

    try:
        protocol = load_protocol(args.protocol)
        total = planned_episodes(protocol, args.split, args.runs)
        human = human_from_args(args)
    except ValueError as exc:
        return _error(str(exc))
    try:
        with progress_bar(total) as progress:
            result = evaluate(
                args.split,
                args.runs,
                protocol=protocol,
                planner=args.planner,
                params=dict(args.param),
                human=human,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=progress,
            )
    except KeyError as exc:  # an unknown planner: its message, not the KeyError's quoting
        return _error(str(exc.args[0]) if exc.args else str(exc))
    except ValueError as exc:
        return _error(str(exc))
    if args.json:
        return _emit(json.dumps(result.to_json(), indent=2))
    return _emit(format_evaluation(result))
