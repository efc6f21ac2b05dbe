"""`steakhouse export --study STUDY --out DIR`: trials/events/questionnaires/participants CSV + codebook.

Reads the database `steakhouse serve` uses (STEAKHOUSE_DATABASE_URL, else SQLite in the data
dir; `--database-url` / `--data-dir` as for serve). It never creates or migrates a database.
The study is named by `--study`, as in every other command; `export STUDY` (positional) still works.
Exit codes: 0 written; 1 no such database or study; 2 bad usage.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "export",
        help="write a study's tidy CSV exports and codebook.md",
        description=(
            "Write trials.csv (one row per participant × trial, ANOVA-ready), events.csv (one "
            "row per tick), questionnaires.csv (one row per answer), participants.csv and "
            "codebook.md (every column) for STUDY into DIR. Streams: bounded memory."
        ),
    )
    parser.add_argument("--study", dest="study_option", metavar="SLUG", help="study slug")
    parser.add_argument(
        "study", nargs="?", default=None, metavar="STUDY", help="study slug (older positional form of --study)"
    )
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument(
        "--database-url",
        default=None,
        help="SQLAlchemy URL (default: STEAKHOUSE_DATABASE_URL, else SQLite in the data dir)",
    )
    parser.add_argument("--data-dir", type=Path, default=None, help="data folder (default ./data)")
    parser.set_defaults(func=run, parser=parser)


def _study_slug(args: argparse.Namespace) -> str:
    given = {s for s in (args.study_option, args.study) if s is not None}
    if len(given) != 1:
        problem = "two different studies given" if given else "the study is missing: --study SLUG"
        args.parser.error(problem)
    return given.pop()


def _database_url(args: argparse.Namespace) -> str:
    from steakhouse.server.settings import Settings

    overrides = {"database_url": args.database_url, "data_dir": args.data_dir}
    return Settings(**{k: v for k, v in overrides.items() if v is not None}).resolved_database_url


def _missing_sqlite_file(url: str) -> Path | None:
    from sqlalchemy.engine import make_url

    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or not parsed.database or parsed.database == ":memory:":
        return None
    path = Path(parsed.database)
    return None if path.exists() else path


def run(args: argparse.Namespace) -> int:
    from sqlalchemy.exc import SQLAlchemyError

    from steakhouse.server.services.exports import export_context
    from steakhouse.store import studies as study_store
    from steakhouse.store.db import Database
    from steakhouse.store.export_files import write_export

    slug = _study_slug(args)
    url = _database_url(args)
    missing = _missing_sqlite_file(url)
    if missing is not None:  # connecting would create an empty database file
        print(f"steakhouse export: no database at {missing} (see --data-dir)", file=sys.stderr)
        return 1
    db = Database(url)
    try:
        with db.session() as session:
            study = study_store.get_study(session, slug=slug)
            if study is None:
                known = ", ".join(s.slug for s in study_store.list_studies(session)) or "none"
                print(
                    f"steakhouse export: no study {slug!r} (studies: {known})",
                    file=sys.stderr,
                )
                return 1
            counts = write_export(session, export_context(session, study), args.out)
    except SQLAlchemyError as exc:
        print(f"steakhouse export: database error: {exc}", file=sys.stderr)
        return 1
    finally:
        db.dispose()
    for name, rows in counts.items():
        print(f"{args.out / name}: {rows} rows")
    print(f"{args.out / 'codebook.md'}: every column described")
    return 0
