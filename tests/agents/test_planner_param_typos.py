"""A misspelt planner parameter is named with the nearest real one, in a study check and on the
command line, instead of pydantic's bare "Extra inputs are not permitted"."""

from __future__ import annotations

import subprocess
import sys

import pytest
from steakhouse.agents.registry import check_params


def test_typo_gets_a_did_you_mean() -> None:
    with pytest.raises(ValueError, match=r"unknown planner parameter 'n_rolouts'; did you mean 'n_rollouts'\?"):
        check_params("fov_aware", {"n_rolouts": 2})


def test_nested_typo_is_named_with_its_table() -> None:
    with pytest.raises(ValueError, match=r"'rewards\.delivr'"):
        check_params("baseline", {"rewards": {"delivr": 5}})


def test_nothing_close_lists_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown planner parameter 'zzz' \(known: n_rollouts, "):
        check_params("fov_aware", {"zzz": 1})


def test_the_cli_says_it() -> None:
    command = ["simulate", "--layout", "practice", "--planner", "fov_aware", "--param", "rollout_dpth=3"]
    proc = subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", *command], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode != 0
    assert "did you mean 'rollout_depth'?" in proc.stderr
