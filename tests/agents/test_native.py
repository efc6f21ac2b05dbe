"""The mypyc-compiled planner modules (steakhouse/_native.py) decide exactly as their pure-Python
sources: the same whole episodes played in a subprocess on the .py files (STEAKHOUSE_PURE=1)
and here on the extensions give the same actions, states and diagnostics at every decision.
And the guard: an extension whose source changed since the build is never used."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from steakhouse import _native

from tests.agents.decision_record import record

REPO = Path(__file__).resolve().parents[2]


def _pure(layouts: tuple[str, ...]) -> dict:
    env = {**os.environ, "STEAKHOUSE_PURE": "1", "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "tests.agents.decision_record", "--print", *layouts]
    done = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, check=True, timeout=600)
    return json.loads(done.stdout)


def test_compiled_modules_decide_as_the_pure_python_ones() -> None:
    if _native.mode() != "compiled":
        pytest.skip(f"the planner modules are not compiled here: {_native.reason()}")
    layouts = ("island_1",)
    pure = _pure(layouts)
    assert pure["mode"] == "pure"
    assert record(layouts) == pure["episodes"]


def _fake_build(root: Path, *, record_hashes: bool = True) -> None:
    suffix = ".cpython-311-x86_64-linux-gnu.so"
    for source in _native.COMPILED:
        path = root / source
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"# {source}\n")
        path.with_name(path.stem + suffix).write_bytes(b"")
    if record_hashes:
        (root / "steakhouse" / _native.RECORD).write_text(json.dumps({"sources": _native.source_hashes(root)}))


def test_guard_uses_extensions_only_while_they_match_their_sources(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(_native.importlib.machinery, "EXTENSION_SUFFIXES", [".cpython-311-x86_64-linux-gnu.so"])
    assert _native.check(tmp_path, {}) == (False, "not built (make native)")
    _fake_build(tmp_path)
    assert _native.check(tmp_path, {}) == (True, "")
    assert _native.check(tmp_path, {"STEAKHOUSE_PURE": "1"}) == (True, "STEAKHOUSE_PURE=1")
    edited = tmp_path / _native.COMPILED[-1]
    edited.write_text(edited.read_text() + "x = 1\n")
    built, why = _native.check(tmp_path, {})
    assert built and why == f"sources changed since the build: {_native.COMPILED[-1]}"
    (tmp_path / "steakhouse" / _native.RECORD).unlink()
    assert _native.check(tmp_path, {}) == (True, f"no build record {_native.RECORD}")
