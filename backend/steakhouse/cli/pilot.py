"""`steakhouse pilot --study SLUG --n N [--base URL] [--seed S] [--out DIR] [--json]`.

N model participants (bots/mind.py) play the study through a real server, then the export is
written under DIR and the study's repeated-measures ANOVA (its DVs by planner × layout) is
reported as `analyze --report` does: report.md, report.html and the plots in DIR, the Markdown
on stdout (or, with --json, the `analyze` JSON plus `n` and `seed`). Without --base a server is
started in this process on a temporary SQLite database, at --tick-hz (default 10: fast, yet
slow enough for the planner to answer within a tick on a loaded 2-core machine; the deadline
miss rate is printed so a rate that cut the planner short shows). With --base the admin token
comes from --admin-token or STEAKHOUSE_ADMIN_TOKEN, and the analysis keeps only this pilot's
participants.

`--seed` seeds the participants' choices and traits; trial seeds are drawn by the server, so
two pilots with one seed are alike in their participants, not identical tick for tick.
Exit codes: 0 analysed; 1 the pilot could not run or be analysed; 2 bad usage.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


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
    parser.add_argument("--tick-hz", type=float, default=10.0, help="tick rate of the in-process server (default 10)")
    parser.add_argument("--concurrency", type=int, default=4, help="participants playing at once (default 4)")
    parser.add_argument("--studies-dir", type=Path, default=None, help="study configs (default the repo's studies/)")
    parser.set_defaults(func=run)


def _problem(message: str, code: int) -> int:
    print(f"steakhouse pilot: {message}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from steakhouse.analysis import AnalysisInputError
    from steakhouse.analysis.report import document, render_markdown
    from steakhouse.bots.pilot import PilotError, PilotResult, local_server, run_pilot
    from steakhouse.cli.study_source import find_study
    from steakhouse.server.services.analysis import DEFAULT_DVS
    from steakhouse.study.errors import StudyError

    if args.n < 1:
        return _problem("--n must be at least 1", 2)
    if args.seed < 0:
        return _problem("--seed must be non-negative", 2)
    if not 0 <= args.noise <= 1:
        return _problem("--noise must be in [0, 1]", 2)
    if args.concurrency < 1 or args.tick_hz <= 0 or args.tick_hz > 60:
        return _problem("--concurrency must be >= 1 and --tick-hz in (0, 60]", 2)
    try:
        config = find_study(args.study, args.studies_dir)
    except StudyError as exc:
        return _problem("; ".join(exc.problems), 1)
    out = args.out or Path(f"pilot-{args.study}-{args.seed}")
    bar = tqdm(total=args.n, desc=f"pilot {args.study}", unit="participant", file=sys.stderr)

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
        )

    try:
        if args.base is None:
            with local_server(tick_hz=args.tick_hz, studies_dir=args.studies_dir) as server:
                result = play(server.base_url, server.admin_token)
        else:
            token = args.admin_token or os.environ.get("STEAKHOUSE_ADMIN_TOKEN")
            if not token:
                return _problem("--base needs --admin-token or STEAKHOUSE_ADMIN_TOKEN (to download the export)", 2)
            result = play(args.base, token)
    except (PilotError, AnalysisInputError, OSError) as exc:
        return _problem(str(exc), 1)
    finally:
        bar.close()
    failed = [r for r in result.reports if not r.ok]
    for report in failed:
        print(f"steakhouse pilot: {report.name} did not finish: {report.error}", file=sys.stderr)
    if result.deadline_miss_rate is not None:
        print(
            f"planner deadline misses: {100 * result.deadline_miss_rate:.2f} % of measured ticks"
            + (" (high: try a lower --tick-hz)" if result.deadline_miss_rate > 0.01 else ""),
            file=sys.stderr,
        )
    if args.json:
        print(json.dumps(result.to_json_dict(), indent=2, allow_nan=False))
    else:
        print(render_markdown(document(result.analysis, f"simulated pilot of {args.study}")), end="")
    written = [result.files.markdown, result.files.html, *result.files.images.values()]
    print(f"wrote the export and {', '.join(map(str, written))}", file=sys.stderr)
    return 0
