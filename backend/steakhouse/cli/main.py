"""The `steakhouse` command: one sub-command module per job, registered here.

Each module under `steakhouse.cli` exposes `register(subparsers)`, which adds its parser and sets
`func` (a callable taking the parsed namespace and returning an exit code). Importing them lazily
keeps `steakhouse layout check` from paying for the web stack.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Sub-command modules, in the order `steakhouse --help` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "steakhouse.cli.serve",
    "steakhouse.cli.cluster",
    "steakhouse.cli.simulate",
    "steakhouse.cli.experiment",
    "steakhouse.cli.layout",
    "steakhouse.cli.study",
    "steakhouse.cli.bots",
    "steakhouse.cli.pilot",
    "steakhouse.cli.power",
    "steakhouse.cli.export",
    "steakhouse.cli.analyze",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="steakhouse",
        description="FOV-aware human-robot collaboration: study platform and simulator.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # command not built yet in this checkout
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
