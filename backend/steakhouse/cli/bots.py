"""`steakhouse bots --study SLUG --n N [--base URL]`: model participants over the real protocol."""

from __future__ import annotations

import argparse
import json
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bots",
        help="run N concurrent model participants against a server, entry to completion code",
        description=(
            "Run N model participants at once against a running server over the real HTTP and websocket "
            "protocol, from entry to completion code; they know only what their frames show. Progress on stderr."
        ),
    )
    parser.add_argument("--study", required=True, help="study slug")
    parser.add_argument("--n", type=int, default=1, help="participants at once (default 1)")
    parser.add_argument("--base", default="http://127.0.0.1:8000", help="server URL (default http://127.0.0.1:8000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bots' choices")
    parser.add_argument(
        "--noise",
        type=float,
        default=0.1,
        help="mean probability of a random or late pick; each participant draws its own (default 0.1)",
    )
    parser.add_argument("--kb-delay", type=int, default=3, help="the participants' acknowledgement delay (default 3)")
    parser.add_argument("--prefix", default=None, help="recruitment id prefix (default random; same prefix resumes)")
    parser.add_argument("--json", action="store_true", help="print the reports as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import asyncio

    from steakhouse.bots.swarm import run_bots, summary_lines

    if args.n < 1:
        print("steakhouse bots: --n must be at least 1", file=sys.stderr)
        return 2
    if not 0 <= args.noise <= 1:
        print("steakhouse bots: --noise must be in [0, 1]", file=sys.stderr)
        return 2
    from tqdm import tqdm

    # A run takes minutes: a bar on stderr (as `pilot` has) says how many have finished.
    with tqdm(total=args.n, desc=f"bots {args.study}", unit="participant", file=sys.stderr) as bar:
        reports = asyncio.run(
            run_bots(
                args.base,
                args.study,
                args.n,
                seed=args.seed,
                noise=args.noise,
                kb_delay=args.kb_delay,
                prefix=args.prefix,
                on_done=lambda report: bar.update(1),
            )
        )
    if args.json:
        json.dump([r.to_dict() for r in reports], sys.stdout, indent=2)
        print()
    else:
        print("\n".join(summary_lines(reports)))
    return 0 if all(r.ok for r in reports) else 1
