"""Sweeps on Dask (sim/sweep.py): job order, identical to a serial run, an existing cluster by
its address, and nothing lost when a worker process dies mid-sweep."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from steakhouse.domain.layout import resolve_layout
from steakhouse.sim.runner import make_config, map_ordered, run_many, run_one
from steakhouse.sim.sweep import check_scheduler, run_jobs

PRACTICE = resolve_layout("practice")
ISLAND = resolve_layout("island_1")


def die_once(marker: str, value: int) -> tuple[int, int]:
    """A job whose first attempt kills the worker process running it (SIGKILL: no cleanup, as
    an out-of-memory kill would); the marker file says it already died once."""
    path = Path(marker)
    if not path.exists():
        path.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return value, os.getpid()


def square(value: int) -> int:
    return value * value


def test_a_local_cluster_gives_the_serial_results_in_job_order() -> None:
    layouts = [PRACTICE, ISLAND]
    serial = run_many(layouts, "greedy", 3, 9)
    seen: list[tuple[str, int]] = []
    parallel = run_many(layouts, "greedy", 3, 9, workers=2, progress=lambda r: seen.append((r.layout, r.seed)))
    assert [(r.layout, r.seed) for r in parallel] == [(r.layout, r.seed) for r in serial]
    assert [r.digest for r in parallel] == [r.digest for r in serial]
    assert [r.summary() | {"decision_ms_p50": 0} for r in parallel] == [
        r.summary() | {"decision_ms_p50": 0} for r in serial
    ]
    assert sorted(seen) == sorted((r.layout, r.seed) for r in serial)  # each once, any order


def test_a_worker_killed_mid_sweep_loses_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "died"
    jobs = [(str(tmp_path / f"alive-{i}"), i) for i in range(6)]
    for marker_path, _ in jobs[:3] + jobs[4:]:
        Path(marker_path).write_text("")  # only job 3 kills its worker
    jobs[3] = (str(marker), 3)
    results = run_jobs(die_once, jobs, workers=2)
    assert [value for value, _pid in results] == list(range(6))
    assert int(marker.read_text()) not in {pid for _value, pid in results}  # the dead one did not return it


def test_an_existing_cluster_by_its_address() -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"}
    ) as c:
        jobs = [(PRACTICE, make_config("greedy"), seed, None) for seed in (4, 5)]
        remote = map_ordered(run_one, jobs, workers=1, scheduler=c.scheduler_address)
        local = map_ordered(run_one, jobs, workers=1)
        assert [r.digest for r in remote] == [r.digest for r in local]
        assert run_jobs(square, [(i,) for i in range(5)], scheduler=c.scheduler_address) == [0, 1, 4, 9, 16]


@pytest.mark.parametrize("address", ["localhost:8786", "tcp://", "tcp://host", "tcp://host:port", "http://h:1"])
def test_a_bad_scheduler_address_is_refused_before_anything_runs(address: str) -> None:
    with pytest.raises(ValueError, match="tcp://HOST:PORT"):
        check_scheduler(address)
    with pytest.raises(ValueError, match="tcp://HOST:PORT"):
        run_jobs(square, [(1,)], scheduler=address)


def test_the_cli_refuses_a_bad_scheduler_in_one_line_and_never_imports_dask_for_it() -> None:
    # `layout check` must stay fast and the web server must not carry Dask: importing the CLI,
    # the runner and the experiments, and refusing a bad address, import none of it.
    code = (
        "import sys, steakhouse.cli.main as m, steakhouse.sim.runner, steakhouse.sim.experiment\n"
        "try:\n    m.main(['simulate', '--layout', 'practice', '--scheduler', 'nowhere'])\n"
        "except SystemExit as e:\n    print('exit', e.code)\n"
        "print(sorted(n for n in sys.modules if n.split('.')[0] in ('dask', 'distributed')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.split("\n")[:2] == ["exit 2", "[]"], out.stderr
    assert "tcp://HOST:PORT" in out.stderr and "Traceback" not in out.stderr


def test_a_serial_sweep_plans_with_the_planners_collector_thresholds_and_restores_the_callers() -> None:
    import gc

    from steakhouse.agents.gc_policy import PLANNER_GC_THRESHOLDS

    before = gc.get_threshold()
    seen = run_jobs(lambda: gc.get_threshold(), [(), ()])
    assert seen == [PLANNER_GC_THRESHOLDS] * 2 and gc.get_threshold() == before
