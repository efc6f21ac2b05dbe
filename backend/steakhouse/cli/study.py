"""`steakhouse study check FILE…`: validate study configs, as `layout check` does for layouts.

Each file is parsed and validated (unknown keys are errors), then checked against the layouts
folder and the engine's planners. Problems go to stderr, one a line, each naming file and field;
exit 0 when every file is valid, 1 otherwise. A contract planner the engine lacks yet is a
warning (it will run as `greedy`), not a failure.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from steakhouse.study.errors import StudyError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("study", help="study configs: validate")
    sub = parser.add_subparsers(dest="study_command", metavar="ACTION", required=True)
    check = sub.add_parser("check", help="validate study config files")
    check.add_argument("files", nargs="+", type=Path, metavar="FILE")
    check.add_argument(
        "--layouts-dir",
        type=Path,
        default=None,
        help="folder of layout TOML files (default: the repository's layouts/)",
    )
    check.set_defaults(func=run_check)


def run_check(args: argparse.Namespace) -> int:
    from steakhouse.agents.registry import planner_names
    from steakhouse.domain.layout import available_layouts
    from steakhouse.study.check import load_checked
    from steakhouse.study.counterbalance import condition_orders

    layouts = available_layouts(args.layouts_dir)
    planners = planner_names()
    ok = True
    for path in args.files:
        try:
            checked = load_checked(path, layout_names=layouts, planner_names=planners)
        except StudyError as exc:
            ok = False
            for problem in exc.problems:
                print(problem, file=sys.stderr)
            continue
        for warning in checked.warnings:
            print(f"warning: {warning}", file=sys.stderr)
        config = checked.config
        print(
            f"{path}: ok: study {config.slug!r}, {len(config.conditions)} conditions, "
            f"{len(condition_orders(config))} orders ({config.counterbalance})"
        )
    return 0 if ok else 1
