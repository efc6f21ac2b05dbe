"""`steakhouse bots` shows its progress on stderr (a run takes minutes), and says who failed."""

from __future__ import annotations

import subprocess
import sys


def test_progress_bar_on_stderr_even_when_nobody_gets_through() -> None:
    # Nothing listens on the discard port: both model participants fail at once, and are counted.
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "steakhouse.cli.main",
            "bots",
            "--study",
            "demo",
            "--n",
            "2",
            "--base",
            "http://127.0.0.1:9",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1
    assert "bots demo:" in proc.stderr and "2/2" in proc.stderr
    assert "0/2 participants reached the completion code" in proc.stdout
