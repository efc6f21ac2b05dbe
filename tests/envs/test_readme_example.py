"""The README's environment example runs as written (a random robot, one episode, its length)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def readme_env_example() -> str:
    """The README's python block that uses steakhouse.envs (the wheel-install test,
    tests/test_packaging.py, runs it too)."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    found = [code for code in blocks if "steakhouse.envs" in code]
    assert found, "no python example of steakhouse.envs in the README"
    return found[0]


def test_the_readme_example_runs_and_prints_the_episode_length() -> None:
    done = subprocess.run([sys.executable, "-c", readme_env_example()], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert re.search(r"\b\d+ ticks\n\Z", done.stdout), done.stdout
