"""Planner variants on a split of the evaluation protocol, against one shared baseline run: how a
parameter of the FOV-aware planner is chosen on the dev split (and an extension reported).

    python bench/variants.py --split dev [--runs N] [--workers N] VARIANT [VARIANT ...]

A VARIANT is a planner name with optional parameters, `fov_aware:stale_subtasks=2` or
`fov_aware_kbcost`. Each is paired with the baseline by (set, kitchen, seed) exactly as
`steakhouse experiment evaluate --planner NAME --param ...` would (the baseline ignores the
FOV-aware parameters, so it is run once). Prints a pooled summary line per variant and measure,
then every variant's full evaluate table. Deterministic.
"""

from __future__ import annotations

import argparse
import sys

from steakhouse.cli.params import parse_param
from steakhouse.sim.evaluate import MEASURES, SPLITS, evaluate_variants, format_evaluation, load_protocol


def parse_variant(text: str) -> tuple[str, dict]:
    name, _, rest = text.partition(":")
    extra = dict(parse_param(kv) for kv in rest.split(",")) if rest else {}
    return name, extra


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--split", required=True, choices=SPLITS)
    parser.add_argument("--runs", type=int, default=None, help="only the first N episode seeds of every set")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("variants", nargs="+", type=parse_variant, metavar="VARIANT")
    args = parser.parse_args(argv)
    evaluations = evaluate_variants(
        args.split, args.variants, args.runs, protocol=load_protocol(), workers=args.workers
    )
    print(f"split {args.split}, pooled over its sets: each variant against the same baseline episodes\n")
    header = ("variant", "measure", "variant mean", "baseline", "diff %", "W/L/T", "Wilcoxon p", "t-test p", "worse")
    rows = []
    for ev in evaluations:
        pooled = ev.to_json()["pooled"]
        for m in MEASURES:
            s = pooled["measures"][m]
            rows.append(
                (
                    ev.planner,
                    m,
                    f"{s['fov_aware']:.3f}",
                    f"{s['baseline']:.3f}",
                    "-" if s["diff_pct"] is None else f"{s['diff_pct']:+.1f}%",
                    f"{s['wins']}/{s['losses']}/{s['ties']}",
                    "-" if s["wilcoxon_p"] is None else f"{s['wilcoxon_p']:.2g}",
                    "-" if s["t_p"] is None else f"{s['t_p']:.2g}",
                    f"{pooled['kitchens_worse'][m]}/{ev.kitchens()}",
                )
            )
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    for r in (header, tuple("-" * w for w in widths), *rows):
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
    for ev in evaluations:
        print()
        print(format_evaluation(ev))
    return 0


if __name__ == "__main__":
    sys.exit(main())
