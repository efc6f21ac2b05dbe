"""Every decision of a few whole episodes, condensed to compare planner versions decision for
decision: per episode the robot's actions, the episode digest (every state) and a hash of every
decision's diagnostics (belief, Q per action, rounds, robot plan, modelled KB gap).

The cache counters (`abstract_evals`, `cache_hits`) are left out of the hash: they say how much
work the caches saved, which a speed-up is meant to change, not what was decided.

    .venv/bin/python -m tests.agents.decision_record   # rewrites fixtures/planner_decisions.json
    .venv/bin/python -m tests.agents.decision_record --print island_1   # prints them as JSON

Regenerate the fixture only when the planner's decisions are meant to change (a semantics change
on main), and say so in the commit.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

from steakhouse.agents.context import kitchen
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import resolve_layout
from steakhouse.sim.episode import run_episode

FIXTURE = Path(__file__).parent / "fixtures" / "planner_decisions.json"
LAYOUTS = ("island_1", "peninsula_2", "u_shaped_3")
PLANNERS = ("fov_aware", "baseline")
# Extension planners, recorded on one layout each (enough to pin their decisions, cheap to replay).
EXTENSIONS = {"fov_aware_kbcost": "u_shaped_3"}
SEEDS = (0, 1)
CACHE_COUNTERS = ("abstract_evals", "cache_hits")


def record(layouts: tuple[str, ...] = LAYOUTS, planners: tuple[str, ...] = PLANNERS) -> list[dict[str, Any]]:
    """The episodes at default parameters, full horizon; one policy per layout and planner plays
    its seeds in turn (warm caches, as a worker does)."""
    out = []
    for name in layouts:
        k = kitchen(resolve_layout(name))
        extra = tuple(p for p, lay in EXTENSIONS.items() if lay == name and planners == PLANNERS)
        for planner in planners + extra:
            policy = make_policy(planner, k, {})
            for seed in SEEDS:
                r = run_episode(k, policy, seed, record=True)
                rows = r.trajectory or []
                infos = [{k: v for k, v in row["robot_info"].items() if k not in CACHE_COUNTERS} for row in rows]
                blob = json.dumps(infos, sort_keys=True, separators=(",", ":")).encode()
                out.append(
                    {
                        "layout": name,
                        "planner": planner,
                        "seed": seed,
                        "timesteps": r.timesteps,
                        "digest": r.digest,
                        "robot_actions": " ".join(row["robot_action"] for row in rows),
                        "decisions_sha256": hashlib.sha256(blob).hexdigest(),
                    }
                )
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] == "--print":  # the episodes of the layouts named after it, as JSON
        from steakhouse import _native

        print(json.dumps({"mode": _native.mode(), "episodes": record(tuple(args[1:]) or LAYOUTS)}))
        return 0
    FIXTURE.write_text(json.dumps(record(), indent=1) + "\n")
    print(f"wrote {FIXTURE}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
