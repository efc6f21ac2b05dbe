"""GET /healthz: for a load balancer's checks and for people.

On the event loop, not the request threadpool: it reads only memory, and a busy threadpool must
not make a proxy think the instance is down. `{"status": "ok"}` while the database answers;
`{"status": "degraded", "database": "unreachable"}` (still 200) while this instance cannot reach
it: its running trials go on ticking from memory and their rows wait to be written, so the proxy
should keep its sockets here; new entries get a 503 meanwhile. `instance` names the instance
(several can share one PostgreSQL). `quarantined_rows`, when present, counts tick rows the
database refused for good since this instance started, kept in `<data_dir>/quarantine/`.
`planner_decisions` and `planner_fallbacks` count the robots' moves since the instance started
and those that were the fallback (the planner missed the tick's deadline);
`planner_fallback_rate` is the fallback share of the last 1000 (server/game/fallback_stats.py),
null before the first: a rising rate says the machine cannot plan for this many trials.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

router = APIRouter(tags=["health"])


@router.get("/healthz")
async def healthz(request: Request) -> dict[str, Any]:
    trials = getattr(request.app.state, "trials", None)
    if trials is None:
        return {"status": "ok"}
    health = trials.trials.health
    body: dict[str, Any] = {"status": "ok" if health.ok else "degraded", "instance": trials.instance_id}
    body["live_trials"] = len(trials.live)
    body.update(trials.pool.fallbacks.to_dict())
    if not health.ok:
        body["database"] = "unreachable"
    kept = trials.trials.storage.quarantine.rows
    if kept:  # rows the database refused for good, kept on disk (server/game/quarantine.py)
        body["quarantined_rows"] = kept
    return body
