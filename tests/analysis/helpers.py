"""Helpers for the analysis tests: the reference data folder, the CLI in a subprocess, and a
tolerance derived from how many digits a published value shows."""

from __future__ import annotations

import json
import subprocess
import sys
from decimal import Decimal
from pathlib import Path

DATA = Path(__file__).parent / "reference"


def published_tolerance(text: str) -> float:
    """Half a unit in the last digit a published value shows ('33.85228' → 5e-6)."""
    exponent = Decimal(text).as_tuple().exponent
    assert isinstance(exponent, int)
    return 0.5 * 10.0**exponent + 1e-15


def assert_published(actual: float | None, text: str, what: str) -> None:
    assert actual is not None, f"{what}: undefined, published {text}"
    tol = published_tolerance(text)
    assert abs(actual - float(text)) <= tol, f"{what}: {actual!r} vs published {text} (±{tol:g})"


def run_cli(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "steakhouse.cli.main", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


def run_cli_json(*args: str | Path) -> dict:
    proc = run_cli(*args, "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def trials_frame(n_subjects: int = 6, seed: int = 7, repeats: int = 1):
    """A trials.csv-shaped table: planner × layout within, one practice trial per participant.

    KB gap is lower with the FOV-aware planner and interruptions depend on the layout, plus
    subject offsets and noise, so the analysis has real effects to find.
    """
    import numpy as np
    import pandas as pd

    rng = np.random.default_rng(seed)
    rows = []
    for s in range(n_subjects):
        pid = f"P{s + 1:03d}"
        offset = rng.normal(0, 1)
        rows.append(
            {
                "participant_id": pid,
                "position": 0,
                "practice": "true",
                "planner": "fov_aware",
                "layout": "island_1",
                "kb_gap_mean": 99.0,  # absurd on purpose: it must never reach the ANOVA
                "interruptions": 99,
            }
        )
        position = 1
        for planner in ("baseline", "fov_aware"):
            for layout in ("island_1", "u_shaped_1"):
                for _ in range(repeats):
                    gap = 2.0 + (0.0 if planner == "baseline" else -0.8) + offset
                    rows.append(
                        {
                            "participant_id": pid,
                            "position": position,
                            "practice": "false",
                            "planner": planner,
                            "layout": layout,
                            "kb_gap_mean": round(gap + rng.normal(0, 0.3), 4),
                            "interruptions": int(max(0, 5 + (3 if layout == "u_shaped_1" else 0) + rng.normal(0, 2))),
                        }
                    )
                    position += 1
    return pd.DataFrame(rows)
