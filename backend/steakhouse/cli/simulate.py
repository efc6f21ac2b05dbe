"""`steakhouse simulate`: headless episodes of the simulated human with a robot planner.

    steakhouse simulate --layout NAME|PATH|all --planner NAME --runs N --seed S [--json]
                        [--human NAME [--human-param KEY=VALUE ...]]

Seeds of the runs are S, S+1, … on every layout. `--json` prints a list with one object per
episode (EpisodeResult.summary() plus the settings used); otherwise a table of mean ± sd per
layout, with a progress bar on stderr when stderr is a terminal. `--human` picks the simulated
human (agents/humans/: greedy by default); the robot's model of the human stays the greedy one,
and the JSON rows say which human played (`human`, `human_params`). Bad input (unknown layout or
planner, a bad parameter) is one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from steakhouse.cli.experiments.common import add_human_options, add_scheduler_option, human_from_args, progress_bar
from steakhouse.cli.experiments.common import positive_int as _positive_int
from steakhouse.cli.params import parse_param
from steakhouse.domain.layout import Layout, LayoutError


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must not be negative, got {value}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="headless episodes with the simulated human",
        description=(
            "Play headless episodes: a robot planner with the simulated human (its FOV and KB), no "
            "server. Prints a table, or with --json one object per episode (timesteps, actions, KB "
            "gap, interruptions, decision times). Takes layout names, TOML or Overcooked-AI .layout files."
        ),
    )
    p.add_argument(
        "--layout",
        action="append",
        required=True,
        metavar="NAME|PATH|all",
        help="a layout name from layouts/, a layout file, or 'all' for the simulation set (repeatable)",
    )
    p.add_argument("--planner", default="greedy", help="robot planner (default: greedy)")
    p.add_argument("--runs", type=_positive_int, default=1, help="episodes per layout (default: 1)")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="seed of the first run (default: 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object per episode")
    p.add_argument("--horizon", type=_positive_int, default=None, help="timestep limit (default: the layout's)")
    p.add_argument("--fov", type=float, default=120.0, metavar="DEGREES", help="human FOV in degrees (default: 120)")
    p.add_argument("--fov-range", type=float, default=None, metavar="TILES", help="FOV range (default: unlimited)")
    p.add_argument("--occlusion", action="store_true", help="counters and stations block the human's sight")
    p.add_argument("--kb-delay", type=_positive_int, default=3, metavar="TICKS", help="KB delay (default: 3)")
    p.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter (repeatable; value read as bool, int, float or string)",
    )
    p.add_argument("--perfect-human", action="store_true", help="the simulated human perceives everything")
    p.add_argument(
        "--budget",
        type=float,
        default=None,
        metavar="SECONDS",
        help="wall-clock budget per robot decision (runs then depend on machine speed)",
    )
    p.add_argument(
        "--workers", type=_positive_int, default=1, help="local worker processes (default 1; >1 starts a Dask cluster)"
    )
    add_scheduler_option(p)
    add_human_options(p)
    p.add_argument(
        "--layouts-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="a folder of your own layouts, added to the shipped ones (also STEAKHOUSE_LAYOUTS_DIR)",
    )
    p.set_defaults(func=run)


def resolve_layouts(specs: list[str], layouts_dir: Path | None = None) -> list[Layout]:
    """Names, paths and 'all', in the order given, each layout once (`layouts_dir`: a lab's
    own, added to the shipped layouts)."""
    from steakhouse.domain.layout import resolve_layout, sim_set

    out: dict[str, Layout] = {}
    for spec in specs:
        path = Path(spec)
        if (path.suffix in (".toml", ".layout") or "/" in spec) and not path.is_file():
            raise KeyError(f"no such layout file: {spec}")
        for layout in sim_set(layouts_dir) if spec == "all" else [resolve_layout(spec, layouts_dir)]:
            out.setdefault(layout.name, layout)
    return list(out.values())


def _error(message: str) -> int:
    print(f"steakhouse simulate: error: {message}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from steakhouse.agents.registry import planner_names
    from steakhouse.perception.fov import FovConfig
    from steakhouse.sim.runner import format_table, make_config, run_many, summarise

    try:
        layouts = resolve_layouts(args.layout, args.layouts_dir)
        if args.planner not in planner_names():
            return _error(f"unknown planner {args.planner!r}; known: {', '.join(planner_names())}")
        config = make_config(
            args.planner,
            dict(args.param),
            fov=FovConfig(args.fov, args.fov_range, args.occlusion),
            kb_delay=args.kb_delay,
            horizon=args.horizon,
            perfect_human=args.perfect_human,
            budget_seconds=args.budget,
            human=human_from_args(args),
        )
    except LayoutError as exc:
        return _error("invalid layout:\n" + "\n".join(str(p) for p in exc.problems))
    except KeyError as exc:
        return _error(str(exc.args[0]) if exc.args else str(exc))
    except ValueError as exc:
        return _error(str(exc))

    try:
        with progress_bar(len(layouts) * args.runs) as progress:
            results = run_many(
                layouts,
                config,
                args.runs,
                args.seed,
                clock=time.perf_counter,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=progress,
            )
    except (KeyError, ValueError) as exc:  # a planner refusing its parameters
        return _error(str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc))

    if args.json:
        by_name = {lay.name: lay for lay in layouts}
        rows = [{**r.summary(), **config.describe(by_name[r.layout])} for r in results]
        return _emit(json.dumps(rows, indent=2))
    table = summarise(results)
    if len(layouts) > 1:
        table += summarise(results, by=("planner",))
    # Which human played, beside the table (the JSON rows carry it per episode).
    return _emit(format_table(table) + f"\n\nsimulated human: {config.human.label}")


def _emit(text: str) -> int:
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        # `simulate … | head`: the reader left; not an error of ours. Silence the flush at exit.
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115
    return 0
