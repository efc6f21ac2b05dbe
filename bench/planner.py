"""Planner speed and budget: per-decision wall time over whole simulated episodes, preparation
cost per layout, and how the task time changes as the planner's budget shrinks.

    .venv/bin/python bench/planner.py [--runs N] [--layout NAME ...] [--quick] [--profile] [--json]
                                      [--no-sweep] [--sweep-runs N]

1. Decision time: fov_aware, baseline and greedy (the reference, measured in the same run) at
   default parameters on each layout of the simulation set, seeds 0..runs-1, the simulated human,
   the layout's horizon. Per planner and layout: decision ms p50 / p95 / max (over every decision
   of the episodes), decisions per second of planner time, mean timesteps to finish, completed
   episodes.
2. Preparation per layout and planner, from cold caches: building the Kitchen (path and FOV
   tables, knowledge model), the policy, its initial memory and the first decision.
3. Budget sweep (fov_aware): (a) n_rollouts x rollout_depth, deterministic, the timesteps to
   finish per setting; (b) a per-decision wall-clock budget (budget_ms, time.perf_counter
   injected as the clock), the timesteps, the share of decisions that hit the budget and the
   rounds completed per decision.
4. --profile: one fov_aware episode under cProfile, the top 15 functions by cumulative time.
5. --compare SRC: A/B against another copy of the code, measured in the same run: per layout,
   a worker process on this tree and one on SRC (a folder holding a `steakhouse` package, e.g.
   another checkout's backend/, put first on PYTHONPATH) play the same episodes in turn (the
   order alternates per layout, so drift in the machine's load falls on both), fov_aware and
   baseline; per decision the CPU time of the planner's thread (time.thread_time) and the wall
   time. Prints p50 / p95 of each side, their ratio, the load average, and whether every
   episode's digest and robot actions agree (the decisions must be identical).

Every part runs with the planner workers' garbage-collector thresholds (agents/gc_policy.py;
`--gc default` for CPython's). Peak RSS (resource.getrusage) is printed at the end. Figures
depend on the machine and its load; nothing is asserted here (tests never time anything).
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import itertools
import json
import os
import pstats
import resource
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy, planner_names
from steakhouse.domain.layout import Layout, resolve_layout, sim_set
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import initial_state
from steakhouse.perception.fov import fov_table
from steakhouse.sim.episode import EpisodeResult, run_episode

PLANNERS = ("fov_aware", "baseline", "greedy")
SWEEP_ROLLOUTS = (1, 2, 4, 8)
SWEEP_DEPTHS = (2, 4, 6)
SWEEP_BUDGETS_MS = (2.0, 5.0, 10.0, 20.0)


@dataclass
class Options:
    runs: int
    sweep_runs: int
    horizon: int | None
    rollouts: tuple[int, ...]
    depths: tuple[int, ...]
    budgets_ms: tuple[float, ...]


def peak_rss_mib() -> float:
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux, bytes on macOS
    return rss / (1024 * 1024) if sys.platform == "darwin" else rss / 1024


# --- 1. decision time --------------------------------------------------------------------------------


def decision_row(layout: Layout, planner: str, results: list[EpisodeResult]) -> dict[str, Any]:
    ms = np.concatenate([np.asarray(r.decision_ms, dtype=float) for r in results])
    return {
        "layout": layout.name,
        "planner": planner,
        "episodes": len(results),
        "decisions": int(ms.size),
        "ms_p50": float(np.percentile(ms, 50)),
        "ms_p95": float(np.percentile(ms, 95)),
        "ms_max": float(ms.max()),
        "decisions_per_s": float(ms.size / (ms.sum() / 1000.0)) if ms.sum() > 0 else float("inf"),
        "timesteps_mean": float(np.mean([r.timesteps for r in results])),
        "timesteps_sd": float(np.std([r.timesteps for r in results], ddof=1)) if len(results) > 1 else 0.0,
        "completed": sum(r.completed for r in results),
    }


def decision_times(layouts: list[Layout], opts: Options) -> list[dict[str, Any]]:
    rows = []
    for layout in layouts:
        k = kitchen(layout)
        for planner in PLANNERS:
            policy = make_policy(planner, k, {})
            results = [
                run_episode(k, policy, seed, horizon=opts.horizon, clock=time.perf_counter) for seed in range(opts.runs)
            ]
            rows.append(decision_row(layout, planner, results))
            print(f"  {layout.name:12s} {planner:9s} done", file=sys.stderr, flush=True)
    return rows


# --- 2. preparation ----------------------------------------------------------------------------------


def preparation(layouts: list[Layout]) -> list[dict[str, Any]]:
    """Cold-cache cost per layout: the Kitchen (path and FOV tables, knowledge model), then per
    planner its construction, initial memory and first decision."""
    planner_names()  # import the planner modules outside the timed region
    rows = []
    for layout in layouts:
        kitchen.cache_clear()
        fov_table.cache_clear()
        state = initial_state(layout)
        t0 = time.perf_counter()
        k = kitchen(layout)
        row: dict[str, Any] = {
            "layout": layout.name,
            "size": f"{layout.width}x{layout.height}",
            "kitchen_ms": 1000 * (time.perf_counter() - t0),
        }
        for planner in PLANNERS:
            t1 = time.perf_counter()
            policy = make_policy(planner, k, {})
            policy.decide(state, policy.initial_memory(state), (), make_rng(0, "robot", 0))
            row[f"{planner}_first_ms"] = 1000 * (time.perf_counter() - t1)
        rows.append(row)
    return rows


# --- 3. budget sweep ---------------------------------------------------------------------------------


def sweep_grid(layouts: list[Layout], opts: Options) -> list[dict[str, Any]]:
    rows = []
    for n, depth in itertools.product(opts.rollouts, opts.depths):
        results = []
        t0 = time.perf_counter()
        for layout in layouts:
            k = kitchen(layout)
            policy = make_policy("fov_aware", k, {"n_rollouts": n, "rollout_depth": depth})
            results += [
                run_episode(k, policy, seed, horizon=opts.horizon, clock=time.perf_counter)
                for seed in range(opts.sweep_runs)
            ]
        ms = np.concatenate([np.asarray(r.decision_ms) for r in results])
        steps = [r.timesteps for r in results]
        rows.append(
            {
                "n_rollouts": n,
                "rollout_depth": depth,
                "episodes": len(results),
                "timesteps_mean": float(np.mean(steps)),
                "timesteps_sd": float(np.std(steps, ddof=1)) if len(steps) > 1 else 0.0,
                "completed": sum(r.completed for r in results),
                "ms_p50": float(np.percentile(ms, 50)),
                "ms_p95": float(np.percentile(ms, 95)),
                "wall_s": time.perf_counter() - t0,
            }
        )
        print(f"  sweep n_rollouts={n} depth={depth} done", file=sys.stderr, flush=True)
    return rows


def sweep_budget(layouts: list[Layout], opts: Options) -> list[dict[str, Any]]:
    rows = []
    for budget_ms in opts.budgets_ms:
        results: list[EpisodeResult] = []
        hits = rounds = decisions = 0
        for layout in layouts:
            k = kitchen(layout)
            policy = make_policy("fov_aware", k, {})
            for seed in range(opts.sweep_runs):
                # run_episode hands the planner Budget(seconds, clock=time.perf_counter) per decision
                # (the same as budget_ms in the planner's config with a caller clock); record=True
                # keeps each decision's diagnostics.
                r = run_episode(
                    k,
                    policy,
                    seed,
                    horizon=opts.horizon,
                    clock=time.perf_counter,
                    budget_seconds=budget_ms / 1000.0,
                    record=True,
                )
                infos = [t["info"] for t in r.trajectory or []]
                hits += sum(bool(i.get("budget_hit")) for i in infos)
                rounds += sum(int(i.get("rounds", 0)) for i in infos)
                decisions += len(infos)
                r.trajectory = None
                results.append(r)
        ms = np.concatenate([np.asarray(r.decision_ms) for r in results])
        steps = [r.timesteps for r in results]
        rows.append(
            {
                "budget_ms": budget_ms,
                "episodes": len(results),
                "timesteps_mean": float(np.mean(steps)),
                "timesteps_sd": float(np.std(steps, ddof=1)) if len(steps) > 1 else 0.0,
                "completed": sum(r.completed for r in results),
                "budget_hit_share": hits / decisions if decisions else 0.0,
                "rounds_mean": rounds / decisions if decisions else 0.0,
                "ms_p50": float(np.percentile(ms, 50)),
                "ms_p95": float(np.percentile(ms, 95)),
                "ms_max": float(ms.max()),
            }
        )
        print(f"  budget {budget_ms} ms done", file=sys.stderr, flush=True)
    return rows


# --- 4. profile --------------------------------------------------------------------------------------


def profile(layout: Layout, horizon: int | None) -> str:
    k = kitchen(layout)
    policy = make_policy("fov_aware", k, {})
    profiler = cProfile.Profile()
    profiler.enable()
    result = run_episode(k, policy, 0, horizon=horizon)
    profiler.disable()
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out).sort_stats("cumulative")
    out.write(f"cProfile: one fov_aware episode on {layout.name}, seed 0, {result.timesteps} timesteps\n")
    stats.print_stats(15)
    return out.getvalue()


# --- 5. A/B against another copy of the code ----------------------------------------------------------

COMPARE_PLANNERS = ("fov_aware", "baseline")


def set_gc(policy: str) -> None:
    """`planner`: the planner workers' collector thresholds (agents/gc_policy.py; the same numbers
    for a tree from before them), `default`: CPython's."""
    if policy == "planner":
        try:
            from steakhouse.agents.gc_policy import PLANNER_GC_THRESHOLDS as thresholds
        except ImportError:
            thresholds = (50_000, 20, 20)
        gc.set_threshold(*thresholds)


def episode_worker(layout_name: str, seeds: int, runs_clock: str) -> dict[str, Any]:
    """One side of --compare: the episodes of one layout, each decision timed by `runs_clock`
    (thread CPU or wall); prints nothing but the JSON result."""
    import steakhouse

    clock = time.thread_time if runs_clock == "cpu" else time.perf_counter
    layout = resolve_layout(layout_name)
    k = kitchen(layout)
    try:
        from steakhouse import _native

        mode = _native.mode()
    except ImportError:  # a tree from before the compiled modules
        mode = "pure"
    where = f"{os.path.dirname(steakhouse.__file__)} ({mode})"
    out: dict[str, Any] = {"steakhouse": where, "episodes": []}
    for planner in COMPARE_PLANNERS:
        policy = make_policy(planner, k, {})
        for seed in range(seeds):
            r = run_episode(k, policy, seed, clock=clock, record=True)
            actions = " ".join(row["robot_action"] for row in r.trajectory or [])
            out["episodes"].append(
                {"planner": planner, "seed": seed, "ms": r.decision_ms, "digest": r.digest, "actions": actions}
            )
    return out


def _run_side(src: str | None, gc_policy: str, layout: str, runs: int, clock: str) -> dict[str, Any]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.abspath(src), env.get("PYTHONPATH")) if p)
    cmd = [sys.executable, os.path.abspath(__file__), "--episode-worker", layout, "--runs", str(runs)]
    cmd += ["--clock", clock, "--gc", gc_policy]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"worker {' '.join(cmd)} failed:\n{done.stderr}")
    return json.loads(done.stdout)


def compare(layouts: list[Layout], src: str, runs: int, repeats: int, gc_policy: str, other_gc: str) -> dict[str, Any]:
    sides: dict[str, dict[str, dict[str, list[float]]]] = {"this": {}, "other": {}}
    where: dict[str, str] = {}
    same = True
    loads = [os.getloadavg()[0]]
    turn = 0
    for _ in range(repeats):
        for layout in layouts:
            for clock in ("cpu", "wall"):
                order = ("this", "other") if turn % 2 == 0 else ("other", "this")
                turn += 1
                setting = {"this": (None, gc_policy), "other": (src, other_gc)}
                got = {side: _run_side(*setting[side], layout.name, runs, clock) for side in order}
                for side, result in got.items():
                    where[side] = result["steakhouse"]
                    for e in result["episodes"]:
                        sides[side].setdefault(e["planner"], {}).setdefault(clock, []).extend(e["ms"])
                for a, b in zip(got["this"]["episodes"], got["other"]["episodes"], strict=True):
                    same = same and a["digest"] == b["digest"] and a["actions"] == b["actions"]
                loads.append(os.getloadavg()[0])
                print(f"  compare {layout.name} {clock} done (load {loads[-1]:.1f})", file=sys.stderr, flush=True)
    rows = []
    for planner in COMPARE_PLANNERS:
        for clock in ("cpu", "wall"):
            a = np.asarray(sides["this"][planner][clock])
            b = np.asarray(sides["other"][planner][clock])
            row: dict[str, Any] = {"planner": planner, "clock": clock, "decisions": int(a.size)}
            for q in (50, 95):
                pa, pb = float(np.percentile(a, q)), float(np.percentile(b, q))
                row[f"this_p{q}"], row[f"other_p{q}"], row[f"ratio_p{q}"] = pa, pb, pa / pb if pb else float("nan")
            row["this_mean"], row["other_mean"] = float(a.mean()), float(b.mean())
            rows.append(row)
    return {
        "gc": gc_policy if gc_policy == other_gc else f"{gc_policy} (this), {other_gc} (other)",
        "this": where.get("this"),
        "other": where.get("other"),
        "identical": same,
        "load_min": min(loads),
        "load_max": max(loads),
        "rows": rows,
    }


def print_compare(c: dict[str, Any]) -> None:
    print(f"5. A/B: this = {c['this']}, other = {c['other']}")
    print(f"   load average (1 min) {c['load_min']:.1f}-{c['load_max']:.1f}; decisions identical: {c['identical']}")
    print(f"   garbage collector thresholds: {c['gc']}")
    print(
        table(
            ["planner", "clock", "decisions", "p50 this", "p50 other", "ratio", "p95 this", "p95 other", "ratio"],
            [
                [
                    r["planner"],
                    r["clock"],
                    str(r["decisions"]),
                    f"{r['this_p50']:.3f}",
                    f"{r['other_p50']:.3f}",
                    f"{r['ratio_p50']:.2f}x",
                    f"{r['this_p95']:.3f}",
                    f"{r['other_p95']:.3f}",
                    f"{r['ratio_p95']:.2f}x",
                ]
                for r in c["rows"]
            ],
        )
    )


# --- printing ----------------------------------------------------------------------------------------


def table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = [
        "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True)))
        for r in (header, *rows)
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def print_report(report: dict[str, Any], opts: Options) -> None:
    print(f"1. Decision time, default parameters, seeds 0..{opts.runs - 1}, simulated human")
    print(
        table(
            ["layout", "planner", "decisions", "p50 ms", "p95 ms", "max ms", "decisions/s", "timesteps", "completed"],
            [
                [
                    r["layout"],
                    r["planner"],
                    str(r["decisions"]),
                    f"{r['ms_p50']:.3f}",
                    f"{r['ms_p95']:.3f}",
                    f"{r['ms_max']:.2f}",
                    f"{r['decisions_per_s']:.0f}",
                    f"{r['timesteps_mean']:.1f} ± {r['timesteps_sd']:.1f}",
                    f"{r['completed']}/{r['episodes']}",
                ]
                for r in report["decisions"]
            ],
        )
    )
    print("\n2. Preparation from cold caches, ms: the Kitchen, then per planner construction + first decision")
    print(
        table(
            ["layout", "size", "kitchen", *PLANNERS],
            [
                [r["layout"], r["size"], f"{r['kitchen_ms']:.1f}", *(f"{r[p + '_first_ms']:.1f}" for p in PLANNERS)]
                for r in report["preparation"]
            ],
        )
    )
    if report.get("sweep_grid"):
        print(f"\n3a. fov_aware budget sweep: n_rollouts x rollout_depth, all layouts x seeds 0..{opts.sweep_runs - 1}")
        print(
            table(
                ["n_rollouts", "depth", "timesteps", "completed", "p50 ms", "p95 ms"],
                [
                    [
                        str(r["n_rollouts"]),
                        str(r["rollout_depth"]),
                        f"{r['timesteps_mean']:.1f} ± {r['timesteps_sd']:.1f}",
                        f"{r['completed']}/{r['episodes']}",
                        f"{r['ms_p50']:.2f}",
                        f"{r['ms_p95']:.2f}",
                    ]
                    for r in report["sweep_grid"]
                ],
            )
        )
    if report.get("sweep_budget"):
        print(
            f"\n3b. fov_aware with a wall-clock budget per decision (time.perf_counter), seeds 0..{opts.sweep_runs - 1}"
        )
        print(
            table(
                ["budget ms", "timesteps", "completed", "budget hit", "rounds/decision", "p50 ms", "p95 ms", "max ms"],
                [
                    [
                        f"{r['budget_ms']:g}",
                        f"{r['timesteps_mean']:.1f} ± {r['timesteps_sd']:.1f}",
                        f"{r['completed']}/{r['episodes']}",
                        f"{100 * r['budget_hit_share']:.0f}%",
                        f"{r['rounds_mean']:.2f}",
                        f"{r['ms_p50']:.2f}",
                        f"{r['ms_p95']:.2f}",
                        f"{r['ms_max']:.2f}",
                    ]
                    for r in report["sweep_budget"]
                ],
            )
        )
    if report.get("profile"):
        print("\n4. " + report["profile"])
    print(f"\npeak RSS {report['peak_rss_mib']:.1f} MiB")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="seeds per layout and planner (default 3)")
    parser.add_argument("--sweep-runs", type=int, default=2, help="seeds per layout in the budget sweep (default 2)")
    parser.add_argument("--layout", action="append", default=None, help="layout name (default: the sim set)")
    parser.add_argument("--quick", action="store_true", help="smoke run: 1 seed, 1 layout, horizon 60, small sweep")
    parser.add_argument("--no-sweep", action="store_true", help="skip the budget sweep")
    parser.add_argument("--profile", action="store_true", help="also profile one fov_aware episode")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument(
        "--compare", metavar="SRC", help="A/B decision time against the steakhouse package in folder SRC (only that)"
    )
    parser.add_argument("--repeats", type=int, default=1, help="--compare: passes over the layouts (default 1)")
    parser.add_argument("--other-gc", choices=("planner", "default"), help="--compare: SRC's --gc (default: the same)")
    parser.add_argument("--episode-worker", metavar="LAYOUT", help=argparse.SUPPRESS)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu", help=argparse.SUPPRESS)
    parser.add_argument(
        "--gc",
        choices=("planner", "default"),
        default="planner",
        help="collector thresholds: the planner workers' (agents/gc_policy.py, the default) or CPython's",
    )
    args = parser.parse_args(argv)
    set_gc(args.gc)
    if args.episode_worker:
        print(json.dumps(episode_worker(args.episode_worker, args.runs, args.clock)))
        return 0
    if args.runs < 1 or args.sweep_runs < 1:
        parser.error("--runs and --sweep-runs must be >= 1")
    layouts = [resolve_layout(n) for n in args.layout] if args.layout else sim_set()
    if not layouts:
        parser.error("no layouts: the simulation set is empty (is the repository's layouts/ folder there?)")
    if args.compare:
        result = compare(layouts, args.compare, args.runs, args.repeats, args.gc, args.other_gc or args.gc)
        if args.json:
            print(json.dumps(result, indent=2))
        else:
            print_compare(result)
        return 0 if result["identical"] else 1
    if args.quick:
        layouts = layouts[:1]
        opts = Options(1, 1, 60, (1, 4), (2, 4), (5.0, 20.0))
    else:
        opts = Options(args.runs, args.sweep_runs, None, SWEEP_ROLLOUTS, SWEEP_DEPTHS, SWEEP_BUDGETS_MS)

    report: dict[str, Any] = {"layouts": [lay.name for lay in layouts]}
    report["preparation"] = preparation(layouts)  # first, while every cache is cold
    report["decisions"] = decision_times(layouts, opts)
    if not args.no_sweep:
        report["sweep_grid"] = sweep_grid(layouts, opts)
        report["sweep_budget"] = sweep_budget(layouts, opts)
    if args.profile:
        report["profile"] = profile(layouts[0], opts.horizon)
    report["peak_rss_mib"] = peak_rss_mib()
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_report(report, opts)
    return 0


if __name__ == "__main__":
    sys.exit(main())
