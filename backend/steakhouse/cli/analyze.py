"""`steakhouse analyze TRIALS.csv --dv COL [--dv …] --within A B [...]` (contract: docs/architecture.md).

Exit codes: 0 analysed; 1 the data cannot be analysed as asked (unreadable file, unknown column,
subjects missing a cell without --drop-incomplete, …), with the reason on stderr; 2 bad usage.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd
from pydantic import ValidationError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyze",
        help="repeated-measures ANOVA and simple effects on a trials CSV",
        description=(
            "k-way within-subject repeated-measures ANOVA (Greenhouse-Geisser corrected; with "
            "--between, a mixed-design ANOVA with type III tests), "
            "simple main effects of the first factor within each level of the second (paired "
            "t-tests, Holm), and cell descriptives. Repeated rows per subject and cell are "
            "averaged; a NaN value makes its cell missing."
        ),
    )
    parser.add_argument("trials", type=Path, metavar="TRIALS.csv", help="long-format CSV")
    parser.add_argument("--dv", action="append", required=True, metavar="COLUMN", help="dependent variable")
    parser.add_argument("--within", nargs="+", required=True, metavar="FACTOR", help="within-subject factors")
    parser.add_argument(
        "--between",
        nargs="+",
        default=[],
        metavar="FACTOR",
        help="between-subject factors (e.g. a between-subject view): a mixed-design ANOVA",
    )
    parser.add_argument(
        "--subject", default="participant_id", help="column naming the subject (default participant_id)"
    )
    parser.add_argument("--json", action="store_true", help="JSON on stdout")
    parser.add_argument(
        "--drop-incomplete",
        action="store_true",
        help="drop (and report) subjects missing a cell instead of refusing",
    )
    parser.add_argument("--include-practice", action="store_true", help="keep rows whose `practice` is true")
    parser.add_argument(
        "--include-excluded",
        action="store_true",
        help="keep rows whose `participant_excluded` is true (left out by default)",
    )
    parser.add_argument("--report", type=Path, metavar="DIR", help="write report.md, report.html and PNG plots")
    parser.set_defaults(func=run)


def _read_csv(path: Path) -> pd.DataFrame:
    # Everything as text: subject ids keep leading zeros; prepare.py types the DVs itself.
    return pd.read_csv(path, dtype=str, encoding="utf-8-sig")


def run(args: argparse.Namespace) -> int:
    from steakhouse.analysis.models import AnalysisSpec
    from steakhouse.analysis.pipeline import run as run_analysis
    from steakhouse.analysis.prepare import AnalysisInputError
    from steakhouse.analysis.report import document, render_markdown, write_report

    try:
        spec = AnalysisSpec(
            dvs=list(dict.fromkeys(args.dv)),
            within=args.within,
            between=args.between,
            subject=args.subject,
            include_practice=args.include_practice,
            drop_incomplete=args.drop_incomplete,
            include_excluded=args.include_excluded,
        )
    except ValidationError as exc:
        messages = "; ".join(error["msg"] for error in exc.errors())
        print(f"steakhouse analyze: {messages}", file=sys.stderr)
        return 2
    try:
        frame = _read_csv(args.trials)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        print(f"steakhouse analyze: cannot read {args.trials}: {exc}", file=sys.stderr)
        return 1
    try:
        analysis = run_analysis(frame, spec)
    except AnalysisInputError as exc:
        print(f"steakhouse analyze: {exc}", file=sys.stderr)
        return 1

    source = str(args.trials)
    if args.json:
        print(json.dumps(analysis.to_json_dict(), indent=2, allow_nan=False))
        for dv, result in analysis.results.items():
            for note in result.notes:
                print(f"note ({dv}): {note}", file=sys.stderr)
    else:
        print(render_markdown(document(analysis, source)), end="")
    if args.report is not None:
        files = write_report(analysis, args.report, source)
        written = [files.markdown, files.html, *files.images.values()]
        print("wrote " + ", ".join(map(str, written)), file=sys.stderr)
    return 0
