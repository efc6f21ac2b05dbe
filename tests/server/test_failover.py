"""Failover after kill -9 (issue 25, item 4): the trials of a killed instance play on elsewhere
before its lease would have run out, because the instance's presence lock vanished with its
database session (store/presence.py). The measurement is bench/failover.py's (its figures are in
docs/results/failover.md); the bound here is the lease itself, which no takeover could beat
before: generous for a loaded machine, and still proof of the change."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from steakhouse.cli.cluster import HAPROXY
from steakhouse.store.leases import LEASE_S

from tests.utils.server import REPO

pytestmark = pytest.mark.skipif(not Path(HAPROXY).exists(), reason="needs Debian's haproxy (.ci/run installs it)")


def _bench():  # bench/ is scripts, not a package
    spec = importlib.util.spec_from_file_location("bench_failover", REPO / "bench" / "failover.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.timeout(1200)
def test_the_killed_instances_trials_resume_before_its_lease_runs_out(pg_url: str) -> None:
    out = _bench().measure(pg_url, instances=2, players=3, runs=1, tick_hz=10.0)
    assert out["affected_trials"] >= 1 and out["recovered_all"], out
    assert out["silence_s"]["max"] < LEASE_S - 0.1, out
