"""Where the KB gap comes from: the per-tick gap of the simulated human split by KB variable kind
(grill, board, sink, what the robot holds) and by the kind of mismatch, for each planner over the
same layouts and seeds as `experiment paper-table`.

    python bench/kb_gap.py [--runs N] [--layouts sim|others|all]

Prints, per planner, the mean per-tick gap contributed by each variable kind and the most common
(KB says, world is) pairs, then the fov_aware - baseline difference per kind. Deterministic.
"""

from __future__ import annotations

import argparse
from collections import Counter, defaultdict

from steakhouse.domain.layout import resolve_layout, sim_set
from steakhouse.domain.state import WorldState
from steakhouse.perception.knowledge import variables, world_status
from steakhouse.sim.runner import make_config, run_one

PLANNERS = ("fov_aware", "baseline")


def _layouts(which: str) -> list:
    sim = sim_set()
    others = [resolve_layout(n) for n in ("island_3", "peninsula_1", "u_shaped_1")]
    return {"sim": sim, "others": others, "all": sim + others}[which]


def _coarse(status: str) -> str:
    return status.split(":")[0]  # onion:1 -> onion, dirty:0 -> dirty


def decompose(layouts: list, planner: str, runs: int) -> tuple[dict[str, float], Counter, int]:
    config = make_config(planner)
    by_kind: dict[str, int] = defaultdict(int)
    pairs: Counter = Counter()
    ticks = 0
    for layout, seed in [(lay, s) for lay in layouts for s in range(runs)]:
        result = run_one(layout, config, seed, record=True)
        kb_vars = variables(layout)
        for row in result.trajectory or []:
            state = WorldState.from_dict(row["state"])
            ticks += 1
            for var in kb_vars:
                believed, true = row["kb"][var.key], world_status(layout, state, var)
                if believed != true:
                    by_kind[var.kind] += 1
                    pairs[(var.kind, _coarse(believed), _coarse(true))] += 1
    return {k: v / ticks for k, v in by_kind.items()}, pairs, ticks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--layouts", choices=("sim", "others", "all"), default="sim")
    args = parser.parse_args()
    layouts = _layouts(args.layouts)
    out = {}
    for planner in PLANNERS:
        kinds, pairs, ticks = decompose(layouts, planner, args.runs)
        out[planner] = kinds
        print(f"{planner}: {ticks} ticks, mean gap {sum(kinds.values()):.3f}")
        for kind in ("grill", "board", "sink", "robot"):
            print(f"  {kind:<6} {kinds.get(kind, 0.0):.3f} per tick")
        for (kind, believed, true), n in pairs.most_common(6):
            print(f"    {kind}: KB {believed!r} vs world {true!r}: {n / ticks:.3f} per tick")
    print("fov_aware - baseline per kind:")
    for kind in ("grill", "board", "sink", "robot"):
        diff = out["fov_aware"].get(kind, 0.0) - out["baseline"].get(kind, 0.0)
        print(f"  {kind:<6} {diff:+.3f}")


if __name__ == "__main__":
    main()
