"""Options shared by the sweep commands (`experiment *`, and where they fit `power`, `pilot`)."""

from __future__ import annotations

import argparse

from steakhouse.cli.simulate import _positive_int


def add_sweep_options(p: argparse.ArgumentParser) -> None:
    """`--workers N`: how many processes run the episodes (default 1)."""
    p.add_argument("--workers", type=_positive_int, default=1, help="worker processes (default 1)")
