"""Sweeps of independent jobs on Dask distributed: the one place episodes leave the process.

`run_jobs(fn, jobs, workers=N, scheduler=None)` returns `[fn(*job) for job in jobs]`, in job
order, whatever order they finish in:

- `scheduler=None, workers <= 1`: in this process, one after another (no Dask at all);
- `scheduler=None, workers > 1`: on a `LocalCluster` of N worker processes, one thread each,
  started for the call and closed after it (no dashboard, quiet logs);
- `scheduler="tcp://HOST:PORT"`: on an existing cluster (`dask scheduler` + `dask worker` on as
  many machines as you like, docs/beyond-one-machine.md); `workers` is then ignored.

An episode is a pure function of its inputs and seed, so where it ran never changes its result.
The jobs should be plain inputs (a Layout, a RunConfig, seeds): the worker builds kitchens and
policies itself (runner.run_one caches them per process), since the compiled state classes are
not all picklable and shipping a planner's memos would cost more than rebuilding them.

A worker that dies mid-sweep loses nothing: its nanny starts a fresh worker and the scheduler
runs the lost tasks again elsewhere (Dask gives up on a task only after it has killed
`distributed.scheduler.allowed-failures` workers, 3 by default; that raises KilledWorker).

Dask is imported only when a sweep actually goes to a cluster, so commands that never sweep
(`layout check`, the web server) do not pay for importing it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

from steakhouse.agents.gc_policy import planning_gc, tune_gc_for_planning

if TYPE_CHECKING:
    from distributed import Client

T = TypeVar("T")


def check_scheduler(address: str) -> str:
    """The address as given, or ValueError for one Dask cannot connect to."""
    scheme, sep, rest = address.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or scheme not in ("tcp", "tls", "inproc", "ws", "wss") or not colon or not host or not port.isdigit():
        raise ValueError(f"scheduler must look like tcp://HOST:PORT, got {address!r}")
    return address


def run_jobs(
    fn: Callable[..., T],
    jobs: Sequence[tuple[Any, ...]],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[T], None] | None = None,
) -> list[T]:
    """`fn(*job)` for every job, results in job order. `fn` must be importable by the workers (a
    module-level function) and the jobs must pickle. `progress` gets each result as it arrives,
    in completion order."""
    if scheduler is not None:
        check_scheduler(scheduler)
    if scheduler is None and (workers <= 1 or len(jobs) <= 1):
        results = []
        with planning_gc():  # as a worker's, for as long as the episodes run here
            for job in jobs:
                result = fn(*job)
                results.append(result)
                if progress:
                    progress(result)
        return results
    with _client(workers, scheduler) as client:
        return _gather_in_order(client, fn, jobs, progress)


def _gather_in_order(
    client: Client, fn: Callable[..., T], jobs: Sequence[tuple[Any, ...]], progress: Callable[[T], None] | None
) -> list[T]:
    import uuid

    from distributed import as_completed

    sweep = uuid.uuid4().hex[:12]  # keys unique on a cluster that several sweeps share
    futures = {
        # pure=False: two jobs with equal arguments are still two episodes.
        client.submit(_call, fn, job, key=f"{getattr(fn, '__name__', 'job')}-{sweep}-{i}", pure=False): i
        for i, job in enumerate(jobs)
    }
    out: list[Any] = [None] * len(jobs)
    for future in as_completed(futures, loop=client.loop):
        result = future.result()
        out[futures[future]] = result
        future.release()  # the cluster may forget it now
        if progress:
            progress(result)
    return out


def _call(fn: Callable[..., T], job: tuple[Any, ...]) -> T:
    """One job on a worker. The worker process does nothing but play episodes, so it takes the
    planners' garbage-collector thresholds (agents/gc_policy.py), as the server's workers do; a
    replacement for a dead worker gets them at its first job too."""
    tune_gc_for_planning()
    return fn(*job)


@contextmanager
def _client(workers: int, scheduler: str | None) -> Iterator[Client]:
    import dask
    from distributed import Client, LocalCluster

    # Dask's own INFO lines (cluster up, worker restarted, ...) are not the command's output.
    with dask.config.set({"logging.distributed": "error"}):
        if scheduler is not None:
            with Client(scheduler, set_as_default=False) as client:
                yield client
            return
        with (
            LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                # No dashboard, and the scheduler's small HTTP endpoint (health, metrics) on a
                # free port: not 8787, which another sweep or cluster on the machine may hold.
                scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"},
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster, set_as_default=False) as client,
        ):
            yield client


__all__ = ["check_scheduler", "run_jobs"]
