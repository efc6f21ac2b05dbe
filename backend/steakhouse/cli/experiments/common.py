"""Options shared by the sweep commands (`experiment *`, `simulate`, `power`): where the episodes
run (`--workers`, `--scheduler`), the simulated human (`--human`, `--human-param`) and the
progress bar."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from steakhouse.cli.params import parse_param

if TYPE_CHECKING:
    from steakhouse.agents.humans import HumanSpec


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def scheduler_address(text: str) -> str:
    """argparse type of --scheduler: a Dask scheduler's tcp://HOST:PORT."""
    from steakhouse.sim.sweep import check_scheduler

    try:
        return check_scheduler(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_scheduler_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scheduler",
        type=scheduler_address,
        default=None,
        metavar="tcp://HOST:PORT",
        help="run the episodes on this existing Dask cluster (`dask scheduler` + `dask worker`); --workers is ignored",
    )


def add_sweep_options(p: argparse.ArgumentParser) -> None:
    """`--workers N`: how many local processes run the episodes (default 1: this one; more start
    a local Dask cluster); `--scheduler ADDRESS`: an existing Dask cluster instead."""
    p.add_argument(
        "--workers", type=positive_int, default=1, help="local worker processes (default 1; >1 starts a Dask cluster)"
    )
    add_scheduler_option(p)


def add_human_options(p: argparse.ArgumentParser) -> None:
    """`--human NAME [--human-param KEY=VALUE ...]`: the simulated human (greedy by default);
    read them back with `human_from_args`."""
    from steakhouse.agents.humans import human_names

    p.add_argument(
        "--human",
        default="greedy",
        metavar="NAME",
        help=f"simulated human model: {', '.join(human_names())} (default: greedy)",
    )
    p.add_argument(
        "--human-param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="a parameter of the human model (repeatable; inf for 'never')",
    )


def human_from_args(args: argparse.Namespace) -> HumanSpec:
    """The validated human of `add_human_options`; ValueError (a clear message) if it is wrong."""
    from steakhouse.agents.humans import make_human

    return make_human(args.human, dict(args.human_param))


@contextmanager
def progress_bar(total: int, unit: str = "episode", desc: str | None = None) -> Iterator[Callable[[Any], None] | None]:
    """A tqdm bar on stderr while the block runs, as a `progress` callback; None (no bar) when
    stderr is not a terminal, so logs and pipes get no control characters."""
    if not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, file=sys.stderr, unit=unit, desc=desc, leave=False) as bar:
        yield lambda _result: bar.update(1)
