"""Every `steakhouse` subcommand, at every depth (`experiment *`, `layout *`, ...), has a
description and help for each of its options and arguments: its `--help` says what it does and
what each option means. The walk is generic, so a subcommand added later is held to it too."""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections.abc import Iterator

import pytest
from steakhouse.cli.main import build_parser


def _subcommands(
    parser: argparse.ArgumentParser, path: tuple[str, ...] = ()
) -> Iterator[tuple[str, argparse.ArgumentParser]]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield " ".join((*path, name)), child
                yield from _subcommands(child, (*path, name))


def _undocumented_options(parser: argparse.ArgumentParser) -> list[str]:
    missing = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if not (action.help or "").strip() or action.help == argparse.SUPPRESS:
            missing.append("/".join(action.option_strings) or action.dest)
    return missing


COMMANDS = list(_subcommands(build_parser()))


def test_the_walk_reaches_nested_subcommands() -> None:
    names = {name for name, _ in COMMANDS}
    assert {"serve", "export", "layout check", "layout list", "study check", "experiment paper-table"} <= names


@pytest.mark.parametrize("name,parser", COMMANDS, ids=[name for name, _ in COMMANDS])
def test_subcommand_has_a_description_and_option_help(name: str, parser: argparse.ArgumentParser) -> None:
    assert (parser.description or "").strip(), f"`steakhouse {name}` has no description"
    missing = _undocumented_options(parser)
    assert not missing, f"`steakhouse {name}` options without help: {missing}"
    assert parser.format_help().startswith("usage:")


def test_help_runs_as_a_command() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", "export", "--help"], capture_output=True, text=True, check=True
    ).stdout
    assert "--study" in out
