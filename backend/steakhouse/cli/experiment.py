"""`steakhouse experiment SUBCOMMAND`: the simulation experiments, one module each under
`steakhouse.cli.experiments` (paper-table, evaluate, behaviours, observability, robustness).

Each module exposes `register(subparsers)` like the top-level commands; a module not present in
this checkout is skipped, so the family can grow one file at a time. Options every sweep shares
(workers, a Dask scheduler, the simulated human) live in `experiments/common.py`.
"""

from __future__ import annotations

import argparse
import importlib

SUBCOMMAND_MODULES: tuple[str, ...] = (
    "steakhouse.cli.experiments.paper_table",
    "steakhouse.cli.experiments.evaluate",
    "steakhouse.cli.experiments.behaviours",
    "steakhouse.cli.experiments.observability",
    "steakhouse.cli.experiments.robustness",
)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "experiment",
        help="the paper's simulation experiments and the evaluation protocol",
        description="Headless experiments: fov_aware against baseline, paired by seed.",
    )
    sub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)
