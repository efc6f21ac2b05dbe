"""The planner's hot modules compiled with mypyc, and the guard that keeps them honest.

`setup.py` compiles the modules in COMPILED (pure Python, mypy-clean) into C extensions placed
next to their sources; Python imports an extension before a .py of the same name. They are
built from these very sources, so they decide exactly as the .py files do (the pure-Python
reference; tests/agents/test_native.py compares whole episodes decision for decision).

An extension is only used while it matches its source: the build writes the SHA-256 of every
compiled source to `_native.json`; if any source differs (edited since the last build, or a
branch switched), or STEAKHOUSE_PURE=1, every module in COMPILED is loaded from its .py
instead. All or none: the extensions call each other directly, so one stale module would
carry its old code into the others. Rebuild with `make native` (or reinstall).
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType

# Source paths relative to the package's parent folder (backend/), in build order.
COMPILED: tuple[str, ...] = (
    "steakhouse/domain/state.py",
    "steakhouse/domain/rules.py",
    "steakhouse/domain/paths.py",
    "steakhouse/domain/subtasks.py",
    "steakhouse/perception/knowledge.py",
    "steakhouse/agents/planners/rollout.py",
    "steakhouse/agents/planners/abstract.py",
)
RECORD = "_native.json"  # written by the build into the package folder
ROOT = Path(__file__).resolve().parent.parent  # the folder that holds the steakhouse package

_state: dict[str, str] = {"mode": "pure", "why": "not built"}


def module_name(source: str) -> str:
    return source.removesuffix(".py").replace("/", ".")


def source_hashes(root: Path = ROOT) -> dict[str, str]:
    return {s: hashlib.sha256((root / s).read_bytes()).hexdigest() for s in COMPILED if (root / s).exists()}


def mode() -> str:
    """ "compiled" when the extensions are in use, else "pure"."""
    return _state["mode"]


def reason() -> str:
    """Why the pure-Python modules are in use ("" when compiled)."""
    return _state.get("why", "")


class _PureFinder(importlib.abc.MetaPathFinder):
    """Finds the COMPILED modules as their .py source files (never the extension)."""

    def __init__(self, names: dict[str, Path]) -> None:
        self.names = names

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        source = self.names.get(fullname)
        if source is None:
            return None
        loader = importlib.machinery.SourceFileLoader(fullname, str(source))
        return importlib.util.spec_from_file_location(fullname, source, loader=loader)


def _has_extension(source: Path) -> bool:
    stem = source.name.removesuffix(".py")
    return any((source.parent / (stem + suffix)).exists() for suffix in importlib.machinery.EXTENSION_SUFFIXES)


def check(root: Path = ROOT, environ: Mapping[str, str] = os.environ) -> tuple[bool, str]:
    """(whether any extension is built, why the pure-Python modules must be used: "" if they
    need not) for the package under `root`."""
    sources = [root / s for s in COMPILED]
    built = [p for p in sources if _has_extension(p)]
    if not built:
        return False, "not built (make native)"
    if environ.get("STEAKHOUSE_PURE") == "1":
        return True, "STEAKHOUSE_PURE=1"
    try:
        recorded = json.loads((root / "steakhouse" / RECORD).read_text())["sources"]
    except (OSError, ValueError, KeyError, TypeError):
        return True, f"no build record {RECORD}"
    if len(built) != len(sources):
        return True, "some compiled modules are missing"
    stale = [s for s, h in source_hashes(root).items() if recorded.get(s) != h]
    if stale or set(recorded) != set(COMPILED):
        return True, f"sources changed since the build: {', '.join(stale) or 'the module list'}"
    return True, ""


def install() -> None:
    """Called once by steakhouse/__init__.py, before any compiled module can be imported."""
    built, why = check()
    if why:
        if built:
            sys.meta_path.insert(0, _PureFinder({module_name(s): ROOT / s for s in COMPILED}))
            if why.startswith("sources changed") or why.startswith("no build") or why.startswith("some"):
                warnings.warn(
                    f"steakhouse: the compiled planner modules do not match their sources ({why}); "
                    "using the pure-Python modules (same decisions, slower). Rebuild with `make native`.",
                    RuntimeWarning,
                    stacklevel=2,
                )
        _state.update(mode="pure", why=why)
    else:
        _state.update(mode="compiled", why="")


def main(argv: list[str] | None = None) -> int:
    """Says which modules are in use (the Makefile's $(NATIVE)); with --fresh, returns 1 when
    extensions are built but no longer match their sources (make rebuilds them then)."""
    args = sys.argv[1:] if argv is None else argv
    built, why = check()
    print(f"steakhouse planner modules: {'compiled (mypyc)' if not why else 'pure Python: ' + why}")
    return 1 if "--fresh" in args and built and why and why != "STEAKHOUSE_PURE=1" else 0
