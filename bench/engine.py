"""Engine speed per simulation layout: raw steps, whole simulated episodes, preparation, memory.

    .venv/bin/python bench/engine.py [--steps N] [--episodes N] [--layout NAME ...] [--json]

- prep ms: building the layout's shortest-path tables and its FOV table (uncached), what a
  server pays once per layout and configuration;
- steps/s: the raw transition `step` under uniformly random joint actions drawn up front from a
  seeded numpy Generator (so only `step` is timed);
- episodes/s and ticks/s: complete episodes of the simulated human with the greedy robot
  (human model, KB update and robot decision included), seeds 0..N-1, no decision timing;
- peak RSS of the whole process at the end (resource.getrusage).
Each figure is the best of --repeats passes, since other work on the machine only slows a pass.
Figures depend on the machine; nothing here is asserted.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from typing import Any

import numpy as np
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import Layout, resolve_layout, sim_set
from steakhouse.domain.paths import build_path_tables
from steakhouse.domain.rules import step
from steakhouse.domain.state import ACTIONS, initial_state
from steakhouse.perception.fov import FovConfig, FovTable
from steakhouse.sim.episode import run_episode


def prep_ms(layout: Layout, repeats: int = 3) -> tuple[float, float]:
    """Best-of-n build time of the path tables and of the FOV table, in ms."""
    paths, fov = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        build_path_tables(layout)
        t1 = time.perf_counter()
        FovTable(layout, FovConfig())
        t2 = time.perf_counter()
        paths.append(t1 - t0)
        fov.append(t2 - t1)
    return 1000 * min(paths), 1000 * min(fov)


def steps_per_second(layout: Layout, steps: int, repeats: int, seed: int = 0) -> float:
    """Best of `repeats` passes (on a shared machine the best pass is the least disturbed)."""
    rng = np.random.default_rng(seed)
    joint = [(ACTIONS[h], ACTIONS[r]) for h, r in rng.integers(len(ACTIONS), size=(steps, 2)).tolist()]
    best = 0.0
    for _ in range(repeats):
        state = initial_state(layout)
        t0 = time.perf_counter()
        for actions in joint:
            state, _ = step(layout, state, actions)
        best = max(best, steps / (time.perf_counter() - t0))
    return best


def episodes_per_second(layout: Layout, episodes: int, repeats: int) -> tuple[float, float, float]:
    """(episodes/s, ticks/s, mean timesteps) of greedy robot + simulated human, best pass."""
    k = kitchen(layout)
    robot = make_policy("greedy", k, {})
    run_episode(k, robot, 0, horizon=20)  # warm caches (lazy FOV sets) before timing
    best = float("inf")
    ticks = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        ticks = sum(run_episode(k, robot, seed).timesteps for seed in range(episodes))
        best = min(best, time.perf_counter() - t0)
    return episodes / best, ticks / best, ticks / episodes


def peak_rss_mib() -> float:
    # ru_maxrss is KiB on Linux, bytes on macOS.
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1024 * 1024) if sys.platform == "darwin" else rss / 1024


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=50_000, help="raw steps per layout (default 50000)")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per layout (default 20)")
    parser.add_argument("--repeats", type=int, default=3, help="timed passes, best one kept (default 3)")
    parser.add_argument("--layout", action="append", default=None, help="layout name (default: the sim set)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    layouts = [resolve_layout(n) for n in args.layout] if args.layout else sim_set()

    rows: list[dict[str, Any]] = []
    for layout in layouts:
        paths_ms, fov_ms = prep_ms(layout, args.repeats)
        eps, tps, mean_t = episodes_per_second(layout, args.episodes, args.repeats)
        rows.append(
            {
                "layout": layout.name,
                "size": f"{layout.width}x{layout.height}",
                "paths_ms": round(paths_ms, 2),
                "fov_ms": round(fov_ms, 2),
                "steps_per_s": round(steps_per_second(layout, args.steps, args.repeats)),
                "episodes_per_s": round(eps, 2),
                "episode_ticks_per_s": round(tps),
                "mean_timesteps": round(mean_t, 1),
            }
        )
    peak = round(peak_rss_mib(), 1)
    if args.json:
        print(json.dumps({"rows": rows, "peak_rss_mib": peak}, indent=2))
        return 0
    header = ["layout", "size", "paths ms", "fov ms", "steps/s", "episodes/s", "ticks/s", "mean T"]
    keys = [
        "layout",
        "size",
        "paths_ms",
        "fov_ms",
        "steps_per_s",
        "episodes_per_s",
        "episode_ticks_per_s",
        "mean_timesteps",
    ]
    table = [header, *([str(r[k]) for k in keys] for r in rows)]
    widths = [max(len(line[i]) for line in table) for i in range(len(header))]
    for i, line in enumerate(table):
        print("  ".join(c.rjust(w) if j > 1 else c.ljust(w) for j, (c, w) in enumerate(zip(line, widths, strict=True))))
        if i == 0:
            print("  ".join("-" * w for w in widths))
    print(
        f"\nraw steps: {args.steps} per layout, random joint actions (seed 0); episodes: greedy robot + "
        f"simulated human, seeds 0..{args.episodes - 1}; peak RSS {peak} MiB"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
