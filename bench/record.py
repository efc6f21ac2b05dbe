"""Run a measuring command and write its output as a results page of the docs.

    python bench/record.py NAME [--title T] [--markdown] -- COMMAND [ARG ...]

writes `docs/results/NAME.md`: the title, the exact command, when it ran, the machine (cores,
load average before and after) and its wall time, then the command's standard output — in a code
block, or as it is with `--markdown` (for commands that print Markdown). Results pages are made
this way only, so no figure in them is typed by hand; re-run the command to refresh a page.
The command's exit status is this script's; on failure nothing is written.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent.parent / "docs" / "results"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", help="page name: docs/results/NAME.md")
    parser.add_argument("--title", default=None, help="page title (default: NAME)")
    parser.add_argument("--markdown", action="store_true", help="the command prints Markdown: keep it as it is")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command and its arguments")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command given (put it after --)")
    load_before = os.getloadavg()
    started = time.perf_counter()
    when = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    proc = subprocess.run(command, stdout=subprocess.PIPE, text=True, check=False)
    seconds = time.perf_counter() - started
    load_after = os.getloadavg()
    if proc.returncode != 0:
        print(f"record: {shlex.join(command)} exited with {proc.returncode}; nothing written", file=sys.stderr)
        return proc.returncode
    body = proc.stdout.rstrip() + "\n" if args.markdown else f"```text\n{proc.stdout.rstrip()}\n```\n"
    page = (
        f"# {args.title or args.name}\n\n"
        f"Made by `{shlex.join(command)}` on {when}: {os.cpu_count()} cores, "
        f"load {load_before[0]:.1f} before and {load_after[0]:.1f} after, {seconds:.0f} s.\n\n{body}"
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{args.name}.md").write_text(page, encoding="utf-8")
    print(f"record: wrote {RESULTS / f'{args.name}.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
