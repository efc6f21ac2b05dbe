"""Engine speed per simulation layout: raw steps, whole simulated episodes, preparation, memory;
episodes per second per core of each planner; A/B against another tree; a whole-episode profile.

    .venv/bin/python bench/engine.py [--steps N] [--episodes N] [--layout NAME ...] [--json]
    .venv/bin/python bench/engine.py --planners [--planner-episodes N] [--compare SRC] [--repeats N]
    .venv/bin/python bench/engine.py --profile PLANNER [--layout NAME]

- prep ms: building the layout's shortest-path tables and its FOV table (uncached), what a
  server pays once per layout and configuration;
- steps/s: the raw transition `step` under uniformly random joint actions drawn up front from a
  seeded numpy Generator (so only `step` is timed);
- episodes/s and ticks/s: complete episodes of the simulated human with the greedy robot
  (human model, KB update and robot decision included), seeds 0..N-1, no decision timing;
- peak RSS of the whole process at the end (resource.getrusage).
Each figure is the best of --repeats passes, since other work on the machine only slows a pass.

--planners: whole episodes of the simulated human with each planner at its defaults
(fov_aware, baseline, greedy), seeds 0..N-1 on every layout, in a fresh process per (layout,
planner), counted per second of that process's CPU time (time.process_time): episodes per second
per core, which other work on a shared machine hardly moves (it takes wall time, not our CPU
time). Kitchen tables and the policy are built before the clock starts (a sweep worker builds them
once per layout). With --compare SRC the same episodes run on the steakhouse package in folder SRC
(e.g. another checkout's backend/, first on PYTHONPATH) in the same run, the two sides
alternating per (layout, planner, pass), and the report gives this/other per planner and whether
every episode's digest agrees (same decisions).

--profile PLANNER: one episode under cProfile, the functions by own time (tottime), and the
share of the episode spent inside the robot's decisions versus the rest (engine, human model, KB
updates, measures).
Figures depend on the machine; nothing here is asserted.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import resource
import subprocess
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


# --- episodes per second per core, by planner ------------------------------------------------------

PLANNERS = ("fov_aware", "baseline", "greedy")


def rate_worker(layout_name: str, planner: str, episodes: int) -> dict[str, Any]:
    """One side of --planners / --compare: `episodes` episodes of one (layout, planner) in this
    process; prints nothing but the JSON result."""
    import steakhouse

    try:
        from steakhouse import _native

        mode = _native.mode()
    except ImportError:  # a tree from before the compiled modules
        mode = "pure"
    try:  # the sweep workers' collector thresholds (sim/sweep.py), where the tree has them
        from steakhouse.agents.gc_policy import tune_gc_for_planning

        tune_gc_for_planning()
    except ImportError:
        pass
    layout = resolve_layout(layout_name)
    k = kitchen(layout)
    policy = make_policy(planner, k, {})
    c0, w0 = time.process_time(), time.perf_counter()
    results = [run_episode(k, policy, seed) for seed in range(episodes)]
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return {
        "steakhouse": f"{os.path.dirname(steakhouse.__file__)} ({mode})",
        "cpu_s": cpu,
        "wall_s": wall,
        "ticks": sum(r.timesteps for r in results),
        "digests": [r.digest for r in results],
    }


def _run_side(src: str | None, layout: str, planner: str, episodes: int) -> dict[str, Any]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.abspath(src), env.get("PYTHONPATH")) if p)
    cmd = [sys.executable, os.path.abspath(__file__), "--rate-worker", layout, planner, str(episodes)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"worker {' '.join(cmd)} failed:\n{done.stderr}")
    return json.loads(done.stdout)


def planner_rates(
    layouts: list[Layout], planners: list[str], episodes: int, repeats: int, src: str | None
) -> dict[str, Any]:
    """Episodes per CPU second per planner (all layouts pooled: total episodes / total CPU), on
    this tree and, with `src`, on that one too, interleaved."""
    sides = ("this", "other") if src else ("this",)
    cpu: dict[str, dict[str, float]] = {side: dict.fromkeys(planners, 0.0) for side in sides}
    wall: dict[str, dict[str, float]] = {side: dict.fromkeys(planners, 0.0) for side in sides}
    ticks: dict[str, dict[str, int]] = {side: dict.fromkeys(planners, 0) for side in sides}
    count: dict[str, int] = dict.fromkeys(planners, 0)
    where: dict[str, str] = {}
    identical = True
    loads = [os.getloadavg()[0]]
    turn = 0
    for _ in range(repeats):
        for layout in layouts:
            for planner in planners:
                order = sides if turn % 2 == 0 else sides[::-1]
                turn += 1
                got = {
                    side: _run_side(src if side == "other" else None, layout.name, planner, episodes) for side in order
                }
                for side, r in got.items():
                    where[side] = r["steakhouse"]
                    cpu[side][planner] += r["cpu_s"]
                    wall[side][planner] += r["wall_s"]
                    ticks[side][planner] += r["ticks"]
                if src:
                    identical = identical and got["this"]["digests"] == got["other"]["digests"]
                count[planner] += episodes
                loads.append(os.getloadavg()[0])
                print(f"  {layout.name:12s} {planner:9s} done (load {loads[-1]:.1f})", file=sys.stderr, flush=True)
    rows = []
    for planner in planners:
        row: dict[str, Any] = {"planner": planner, "episodes": count[planner]}
        for side in sides:
            row[f"{side}_eps_per_cpu_s"] = count[planner] / cpu[side][planner]
            row[f"{side}_eps_per_wall_s"] = count[planner] / wall[side][planner]
            row[f"{side}_ms_cpu_per_tick"] = 1000 * cpu[side][planner] / ticks[side][planner]
        if src:
            row["ratio"] = row["this_eps_per_cpu_s"] / row["other_eps_per_cpu_s"]
        rows.append(row)
    return {
        "rows": rows,
        "this": where.get("this"),
        "other": where.get("other"),
        "identical": identical if src else None,
        "load_min": min(loads),
        "load_max": max(loads),
        "layouts": [lay.name for lay in layouts],
        "seeds": episodes,
        "passes": repeats,
    }


def print_rates(report: dict[str, Any]) -> None:
    compare = report["other"] is not None
    print(f"Episodes per second per core (episodes / process CPU s), this = {report['this']}")
    if compare:
        print(f"other = {report['other']}; every episode's digest identical: {report['identical']}")
    header = ["planner", "episodes", "this eps/CPU-s", "this ms CPU/tick", "this eps/wall-s"]
    if compare:
        header += ["other eps/CPU-s", "other ms CPU/tick", "this/other"]
    lines = [header]
    for r in report["rows"]:
        line = [
            r["planner"],
            str(r["episodes"]),
            f"{r['this_eps_per_cpu_s']:.3f}",
            f"{r['this_ms_cpu_per_tick']:.3f}",
            f"{r['this_eps_per_wall_s']:.3f}",
        ]
        if compare:
            line += [f"{r['other_eps_per_cpu_s']:.3f}", f"{r['other_ms_cpu_per_tick']:.3f}", f"{r['ratio']:.2f}x"]
        lines.append(line)
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    for i, line in enumerate(lines):
        print(
            "  ".join(c.ljust(w) if j == 0 else c.rjust(w) for j, (c, w) in enumerate(zip(line, widths, strict=True)))
        )
        if i == 0:
            print("  ".join("-" * w for w in widths))
    print(
        f"\nlayouts {', '.join(report['layouts'])}; seeds 0..{report['seeds'] - 1}, {report['passes']} pass(es) per "
        "layout and side; planners at their defaults, the planner GC thresholds; load average (1 min) "
        f"{report['load_min']:.1f}-{report['load_max']:.1f} "
        "(a loaded machine lowers the wall-clock rate, much less the CPU one)"
    )


# --- a whole episode under cProfile ------------------------------------------------------------------


def profile_episode(layout: Layout, planner: str, top: int = 25) -> str:
    k = kitchen(layout)
    policy = make_policy(planner, k, {})
    run_episode(k, policy, 1, horizon=20)  # warm the lazy tables, as a sweep worker's later episodes are
    profiler = cProfile.Profile()
    profiler.enable()
    result = run_episode(k, policy, 0)
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = stats.total_tt  # type: ignore[attr-defined]
    decide = sum(ct for (_f, _l, name), (_cc, _nc, _tt, ct, _callers) in stats.stats.items() if name == "decide")  # type: ignore[attr-defined]
    out = io.StringIO()
    out.write(
        f"cProfile: one {planner} episode on {layout.name}, seed 0, {result.timesteps} timesteps, "
        f"{total:.2f} s under the profiler; in robot decisions (decide, cumulative) {decide:.2f} s "
        f"({100 * decide / total:.0f} %), the rest (engine, human model, KB updates, measures) "
        f"{total - decide:.2f} s ({100 * (total - decide) / total:.0f} %)\n"
    )
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(top)
    return out.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=50_000, help="raw steps per layout (default 50000)")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per layout (default 20)")
    parser.add_argument("--repeats", type=int, default=3, help="timed passes, best one kept (default 3)")
    parser.add_argument("--layout", action="append", default=None, help="layout name (default: the sim set)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument("--planners", action="store_true", help="episodes/s per core of each planner (only that)")
    parser.add_argument("--planner", action="append", choices=PLANNERS, help="--planners: only these (repeatable)")
    parser.add_argument("--planner-episodes", type=int, default=2, help="--planners: seeds per layout (default 2)")
    parser.add_argument("--compare", metavar="SRC", help="--planners: A/B against the steakhouse package in SRC")
    parser.add_argument("--profile", metavar="PLANNER", choices=PLANNERS, help="one episode under cProfile (only that)")
    parser.add_argument("--rate-worker", nargs=3, metavar=("LAYOUT", "PLANNER", "N"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.rate_worker:
        name, planner, n = args.rate_worker
        print(json.dumps(rate_worker(name, planner, int(n))))
        return 0
    layouts = [resolve_layout(n) for n in args.layout] if args.layout else sim_set()
    if args.profile:
        print(profile_episode(layouts[0], args.profile))
        return 0
    if args.planners or args.compare:
        planners = args.planner or list(PLANNERS)
        report = planner_rates(layouts, planners, args.planner_episodes, args.repeats, args.compare)
        if args.json:
            print(json.dumps(report, indent=2))
        else:
            print_rates(report)
        return 0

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
