"""`steakhouse pilot --study SLUG --n N [--base URL] [--seed S] [--out DIR] [--json]`.

N model participants (bots/mind.py) play the study through a real server, then the export is
written under DIR and the study's repeated-measures ANOVA (its DVs by planner × layout) is
reported as `analyze --report` does: report.md, report.html and the plots in DIR, the Markdown
on stdout (or, with --json, the `analyze` JSON plus `n`, `seed` and `quality`). Every report
starts with the planner's deadline misses and the share of trials completed, and says "not an
estimate" when misses exceed 1 % or completion is under 90 %.

Without --base a server is started in this process on a temporary SQLite database, on the
simulated clock (server/game/sim_clock.py): a tick waits for the planner's decision and for
every participant's answer, and trial seeds come from --seed, so the same --seed gives the same
trials and the same analysed numbers on a loaded and on an idle machine. `--wall-clock` runs
that server on the wall clock instead, at --tick-hz (default 10), as a real study runs: then
the result depends on the machine's load, and the deadline misses show by how much. With
--base (a running server, always on the wall clock) the admin token comes from --admin-token or
STEAKHOUSE_ADMIN_TOKEN, the analysis keeps only this pilot's participants, and trial seeds are
the server's own (random).

Exit codes: 0 analysed; 1 the pilot could not run or be analysed; 2 bad usage.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from steakhouse.cli.experiments.common import add_human_options

if TYPE_CHECKING:
    from steakhouse.agents.humans import Population


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "pilot",
        help="a simulated pilot: N model participants through a server, export, ANOVA report",
        description=(
            "A simulated pilot: N model participants play the study through a real server (one in this "
            "process unless --base), then the export and the study's ANOVA report are written under --out."
        ),
    )
    parser.add_argument("--study", required=True, help="study slug")
    parser.add_argument("--n", type=int, required=True, help="participants")
    parser.add_argument("--base", default=None, help="a running server (default: one in this process)")
    parser.add_argument("--admin-token", default=None, help="admin token for --base (default STEAKHOUSE_ADMIN_TOKEN)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the participants (default 0)")
    parser.add_argument(
        "--out", type=Path, default=None, help="folder for the export and report (default pilot-SLUG-SEED)"
    )
    parser.add_argument("--json", action="store_true", help="the analyze JSON plus n and seed on stdout")
    parser.add_argument("--noise", type=float, default=0.1, help="mean chance of a random or late pick (default 0.1)")
    add_human_options(parser)
    parser.add_argument(
        "--population",
        action="append",
        default=[],
        metavar="TRAIT=MEAN:SD",
        help="a trait of the human model drawn once per participant (repeatable; greedy, epsilon, mismatch)",
    )
    parser.add_argument(
        "--wall-clock",
        action="store_true",
        help="run the in-process server on the wall clock (results then depend on the machine's load)",
    )
    parser.add_argument(
        "--tick-hz",
        type=float,
        default=None,
        help="tick rate of the in-process server (default: the study's on the simulated clock, 10 on the wall clock)",
    )
    parser.add_argument("--concurrency", type=int, default=4, help="participants playing at once (default 4)")
    parser.add_argument("--studies-dir", type=Path, default=None, help="study configs (default the repo's studies/)")
    parser.set_defaults(func=run)


def population_of(args: argparse.Namespace) -> Population | None:
    """The participants' population (None: greedy with --noise); ValueError if malformed."""
    from steakhouse.agents.humans import parse_population
    from steakhouse.bots.frame_human import check_pilot_model

    if args.human == "greedy" and not args.human_param and not args.population:
        return None
    check_pilot_model(args.human)
    fixed = []
    for key, value in args.human_param:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ValueError(f"--human-param {key}={value!r}: give a number")
        fixed.append(f"{key}={value}:0")
    return parse_population(args.human, [*fixed, *args.population])


def _problem(message: str, code: int) -> int:
    print(f"steakhouse pilot: {message}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from steakhouse.analysis import AnalysisInputError
    from steakhouse.analysis.report import document, render_markdown
    from steakhouse.bots.pilot import PilotError, PilotResult, local_server, quality_blocks, run_pilot
    from steakhouse.cli.study_source import find_study
    from steakhouse.server.services.analysis import DEFAULT_DVS
    from steakhouse.study.errors import StudyError

    if args.n < 1:
        return _problem("--n must be at least 1", 2)
    if args.seed < 0:
        return _problem("--seed must be non-negative", 2)
    if not 0 <= args.noise <= 1:
        return _problem("--noise must be in [0, 1]", 2)
    if args.concurrency < 1 or (args.tick_hz is not None and not 0 < args.tick_hz <= 60):
        return _problem("--concurrency must be >= 1 and --tick-hz in (0, 60]", 2)
    try:
        population = population_of(args)
    except ValueError as exc:
        return _problem(str(exc), 2)
    try:
        config = find_study(args.study, args.studies_dir)
    except StudyError as exc:
        return _problem("; ".join(exc.problems), 1)
    out = args.out or Path(f"pilot-{args.study}-{args.seed}")
    bar = tqdm(total=args.n, desc=f"pilot {args.study}", unit="participant", file=sys.stderr)

    simulated = args.base is None and not args.wall_clock

    def play(base: str, token: str) -> PilotResult:
        return run_pilot(
            base,
            token,
            args.study,
            n=args.n,
            seed=args.seed,
            out=out,
            dvs=DEFAULT_DVS,
            noise=args.noise,
            kb_delay=config.kb_delay,
            concurrency=args.concurrency,
            on_done=lambda report: bar.update(1),
            simulated_clock=simulated,
            # A fresh database each time: the same ids, so the same trial seeds, on every run.
            prefix=f"pilot-{args.seed}" if simulated else None,
            population=population,
        )

    try:
        if args.base is None:
            tick_hz = args.tick_hz if simulated else (args.tick_hz or 10.0)
            seed = args.seed if simulated else None
            with local_server(tick_hz=tick_hz, studies_dir=args.studies_dir, simulated_seed=seed) as server:
                result = play(server.base_url, server.admin_token)
        else:
            token = args.admin_token or os.environ.get("STEAKHOUSE_ADMIN_TOKEN")
            if not token:
                return _problem("--base needs --admin-token or STEAKHOUSE_ADMIN_TOKEN (to download the export)", 2)
            result = play(args.base, token)
    except (PilotError, AnalysisInputError, OSError) as exc:
        bar.close()  # first: the bar's line has no newline, and the cause must get a line of its own
        return _problem(str(exc), 1)
    finally:
        bar.close()
    failed = [r for r in result.reports if not r.ok]
    for report in failed:
        print(f"steakhouse pilot: {report.name} did not finish: {report.error}", file=sys.stderr)
    print(f"steakhouse pilot: {result.quality.headline()}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_json_dict(), indent=2, allow_nan=False))
    else:
        blocks = document(
            result.analysis, f"simulated pilot of {args.study}", preface=quality_blocks(result.quality, result.human)
        )
        print(render_markdown(blocks), end="")
    written = [result.files.markdown, result.files.html, *result.files.images.values()]
    print(f"wrote the export and {', '.join(map(str, written))}", file=sys.stderr)
    return 0
