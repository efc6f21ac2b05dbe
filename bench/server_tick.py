"""The server's own CPU per trial per tick, in-process, part by part: what `LiveTrial.tick` and
the storage do for one trial at one tick, without the network, the event loop or the planner.

    .venv/bin/python bench/server_tick.py [--trials N] [--ticks N] [--layout NAME] [--compare SRC]
                                          [--repeats N] [--json]

N trials of the greedy robot on island_1 (the layout bench/server.py plays) are stepped in turn
through the server's own objects (server/game/trial_runner.py, frames, json_text, the pipe's
pickling); a scripted participant picks a subtask whenever the last one ended (seeded). Each
part is timed on the thread's CPU clock (time.thread_time), summed over every tick of every
trial; per tick:
- human: the participant's move (`TrialRunner.human_move`);
- robot: taking the planner's answer (`robot_move`; the decision itself is a worker's CPU and
  is computed outside the timed parts here);
- step: `TrialRunner.advance` (engine step, KB update, gap, FOV, digest, the tick's row);
- row: encoding the row for the events table (`json_text.fragment`, as live.py does);
- frame: building the masked participant frame and its JSON (`LiveTrial.frame` + the socket's
  `json_text.dumps`);
- pipe: pickling the next decision request and unpickling the answer (the worker pipe's
  `Connection.send`/`recv` do this in the server process);
- snapshot: the resume point written at each flush (every FLUSH_INTERVAL_S at 5 Hz), per tick.
With --compare SRC the same probe runs on the steakhouse package in folder SRC in a subprocess,
alternating with this tree's, and the ratio of the totals is printed. The real server adds the
event loop, the websocket sends, the database write and the pool's bookkeeping; bench/server.py
measures all of it (its "server CPU per tick"). Nothing here is asserted.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import pickle
import subprocess
import sys
import time
from typing import Any

PARTS = ("human", "robot", "step", "row", "frame", "pipe", "snapshot")
HZ = 5.0


def probe(layout_name: str, trials: int, ticks: int) -> dict[str, Any]:
    import numpy as np
    import steakhouse
    from steakhouse import json_text
    from steakhouse.agents.context import kitchen
    from steakhouse.agents.registry import make_policy
    from steakhouse.domain import subtasks
    from steakhouse.domain.layout import resolve_layout
    from steakhouse.domain.seeding import make_rng
    from steakhouse.server.game.lifecycle import FLUSH_INTERVAL_S
    from steakhouse.server.game.trial_runner import DecisionResult, TrialRunner

    try:
        from steakhouse import _native

        mode = _native.mode()
    except ImportError:
        mode = "pure"
    k = kitchen(resolve_layout(layout_name))
    policy = make_policy("greedy", k, {})
    flush_every = max(1, round(FLUSH_INTERVAL_S * HZ))
    runners = [TrialRunner(k, seed=seed, max_ticks=ticks) for seed in range(trials)]
    gc.freeze()  # as the server does once it has started (manager.tune_for_latency)
    picks = np.random.default_rng(0)
    spent = dict.fromkeys(PARTS, 0.0)
    clock = time.thread_time
    done_ticks = 0
    answers: dict[int, bytes] = {}
    for _tick in range(ticks):
        for i, runner in enumerate(runners):
            if runner.over:
                continue
            if runner.subtask is None:  # the participant picks again (outside the timed parts)
                offered = subtasks.available(runner.state.human.holding)
                runner.pick(offered[int(picks.integers(len(offered)))])
            # The worker's answer for this state, as it arrives through the pipe.
            request = runner.decision_request()
            memory = policy.initial_memory(request.state) if request.fresh_memory else request.memory
            decision = policy.decide(request.state, memory, request.events, make_rng(i, "robot", request.tick))
            answers[i] = pickle.dumps(
                (0, "ok", DecisionResult(request.tick, decision.action, decision.memory, dict(decision.info), 0.01))
            )
            t0 = clock()
            _, _, result = pickle.loads(answers[i])
            t1 = clock()
            robot = runner.robot_move(result, planner_ms=0.5)
            t2 = clock()
            human = runner.human_move()
            t3 = clock()
            row = runner.advance(human, robot, lateness_ms=0.1, extra={"elapsed_s": 0.2})
            t4 = clock()
            json_text.fragment(row, default=str)
            t5 = clock()
            if not runner.over:
                pickle.dumps(("decide", 1, None, runner.decision_request(), None, 0.0))
            t6 = clock()
            json_text.dumps(runner.frame(status="running", time_left_s=100.0))
            t7 = clock()
            if runner.state.tick % flush_every == 0:
                json_text.dumps(runner.snapshot())
            t8 = clock()
            spent["pipe"] += (t1 - t0) + (t6 - t5)
            spent["robot"] += t2 - t1
            spent["human"] += t3 - t2
            spent["step"] += t4 - t3
            spent["row"] += t5 - t4
            spent["frame"] += t7 - t6
            spent["snapshot"] += t8 - t7
            done_ticks += 1
    return {
        "steakhouse": f"{os.path.dirname(steakhouse.__file__)} ({mode})",
        "ticks": done_ticks,
        "us_per_tick": {part: 1e6 * s / done_ticks for part, s in spent.items()},
    }


def _side(src: str | None, args: argparse.Namespace) -> dict[str, Any]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.abspath(src), env.get("PYTHONPATH")) if p)
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", "--layout", args.layout]
    cmd += ["--trials", str(args.trials), "--ticks", str(args.ticks)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stderr}")
    return json.loads(done.stdout)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=20, help="trials stepped in turn (default 20)")
    parser.add_argument("--ticks", type=int, default=100, help="ticks per trial (default 100)")
    parser.add_argument("--layout", default="island_1")
    parser.add_argument("--compare", metavar="SRC", help="A/B against the steakhouse package in folder SRC")
    parser.add_argument("--repeats", type=int, default=3, help="passes per side (default 3; the median counts)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(probe(args.layout, args.trials, args.ticks)))
        return 0
    sides = ("this", "other") if args.compare else ("this",)
    runs: dict[str, list[dict[str, Any]]] = {side: [] for side in sides}
    loads = [os.getloadavg()[0]]
    for turn in range(args.repeats):
        for side in sides if turn % 2 == 0 else sides[::-1]:
            runs[side].append(_side(args.compare if side == "other" else None, args))
            loads.append(os.getloadavg()[0])
    report: dict[str, Any] = {"load_min": min(loads), "load_max": max(loads), "sides": {}}
    for side in sides:
        # The pass with the median total: one disturbed pass does not move it.
        ordered = sorted(runs[side], key=lambda r: sum(r["us_per_tick"].values()))
        median = ordered[len(ordered) // 2]
        report["sides"][side] = {**median, "total_us": sum(median["us_per_tick"].values())}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    this = report["sides"]["this"]
    print(f"Server CPU per trial per tick, in-process probe ({this['ticks']} ticks, median of {args.repeats} passes)")
    print(f"this = {this['steakhouse']}")
    if args.compare:
        print(f"other = {report['sides']['other']['steakhouse']}")
    header = f"{'part':10s} {'this us':>9s}" + (f" {'other us':>9s} {'this/other':>10s}" if args.compare else "")
    print(header)
    print("-" * len(header))
    for part in [*PARTS, "total"]:
        a = this["total_us"] if part == "total" else this["us_per_tick"][part]
        line = f"{part:10s} {a:9.1f}"
        if args.compare:
            other = report["sides"]["other"]
            b = other["total_us"] if part == "total" else other["us_per_tick"][part]
            line += f" {b:9.1f} {a / b if b else float('nan'):9.2f}x"
        print(line)
    print(f"\nload average (1 min) {report['load_min']:.1f}-{report['load_max']:.1f}; thread CPU time, greedy robot")
    return 0


if __name__ == "__main__":
    sys.exit(main())
