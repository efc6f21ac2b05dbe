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
    parser = subparsers.add_parser(
        "study", help="study configs: validate", description="Study config files (TOML): validate them."
    )
    sub = parser.add_subparsers(dest="study_command", metavar="ACTION", required=True)
    check = sub.add_parser(
        "check",
        help="validate study config files",
        description=(
            "Validate study TOML files (a folder stands for the files in it) against the layouts and "
            "planners: each problem on stderr naming file and field; exit 1 if any."
        ),
    )
    check.add_argument("files", nargs="+", type=Path, metavar="FILE", help="study TOML files or folders of them")
    check.add_argument(
        "--layouts-dir",
        type=Path,
        default=None,
        help="a folder of your own layout files, added to the shipped ones (also STEAKHOUSE_LAYOUTS_DIR)",
    )
    check.set_defaults(func=run_check)


def _expand(paths: list[Path]) -> list[Path]:
    """Files as given; a folder stands for its study TOML files, sorted."""
    out: list[Path] = []
    for path in paths:
        out.extend(sorted(path.glob("*.toml")) if path.is_dir() else [path])
    return out


def run_check(args: argparse.Namespace) -> int:
    from steakhouse.agents.registry import planner_names
    from steakhouse.domain.layout import available_layouts
    from steakhouse.study.check import load_checked
    from steakhouse.study.counterbalance import condition_orders

    layouts = available_layouts(args.layouts_dir)
    planners = planner_names()
    ok = True
    for path in _expand(args.files):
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
