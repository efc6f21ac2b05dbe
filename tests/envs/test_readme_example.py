"""The README's environment example runs as written (a random robot, one episode, a return)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_example_runs_and_prints_the_return() -> None:
    section = README.read_text(encoding="utf-8").split("## Environments for training agents", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None, "no python example in the README's environments section"
    done = subprocess.run([sys.executable, "-c", code.group(1)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert re.fullmatch(r"return -?\d+\.\d+ after \d+ ticks\n", done.stdout), done.stdout
