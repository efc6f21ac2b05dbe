"""Builds the planner's hot modules with mypyc (backend/steakhouse/_native.py lists them and
explains the guard), and ships the repository's top-level data folders (layouts/, studies/,
frontend/, migrations/) inside the package as `steakhouse/_data/...` (steakhouse/repo.py finds
them there through importlib.resources). Everything else is in pyproject.toml.

The compiled modules are optional: with STEAKHOUSE_PURE=1, without a C compiler, or when mypyc
fails, the package installs as pure Python (the same decisions, slower) and says so.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import shutil
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
BACKEND = HERE / "backend"
RECORD = "_native.json"
DATA = ("layouts", "studies", "frontend", "migrations")  # repo.py's SHIPPED
DATA_PACKAGE_DIR = "_data"  # repo.py's DATA_PACKAGE_DIR


def compiled_sources() -> tuple[str, ...]:
    native = BACKEND / "steakhouse" / "_native.py"
    if not native.exists():  # a dependency-only install (the Dockerfile's first layer)
        return ()
    return tuple(s for s in read_compiled(native.read_text()) if (BACKEND / s).exists())


def read_compiled(source: str) -> tuple[str, ...]:
    """The COMPILED tuple of _native.py's source, read as a literal (nothing of it is run)."""
    for node in ast.parse(source).body:
        target = node.target if isinstance(node, ast.AnnAssign) else None
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
        if isinstance(target, ast.Name) and target.id == "COMPILED" and node.value is not None:
            value = ast.literal_eval(node.value)
            if not (isinstance(value, tuple) and all(isinstance(s, str) for s in value)):
                raise ValueError("_native.py: COMPILED must be a tuple of source paths")
            return value
    raise ValueError("_native.py defines no COMPILED tuple")


def say(message: str) -> None:
    print(f"steakhouse setup: {message}", file=sys.stderr, flush=True)


def remove_old_build() -> None:
    """A failed build leaves no extensions of an earlier one behind (they would be stale: the
    guard would refuse them, and `make` would try to rebuild them every time)."""
    for source in SOURCES:
        path = BACKEND / source
        for old in path.parent.glob(path.stem + ".*.so"):
            old.unlink()
    for old in BACKEND.glob("steakhouse_native__mypyc.*.so"):
        old.unlink()
    (BACKEND / "steakhouse" / RECORD).unlink(missing_ok=True)


class NativeBuild(build_ext):
    """build_ext that falls back to pure Python when the C build fails, and records the hashes of
    the sources it compiled next to the extensions (the guard in _native.py checks them)."""

    def run(self) -> None:
        try:
            super().run()
        except Exception as exc:  # no compiler, no Python headers, a mypyc error: stay pure Python
            say(f"compiling the planner modules failed ({type(exc).__name__}: {exc}); installing pure Python")
            self.extensions = []
            remove_old_build()
            return
        record = {"sources": {s: hashlib.sha256((BACKEND / s).read_bytes()).hexdigest() for s in SOURCES}}
        targets = {Path(self.build_lib) / "steakhouse"}
        if self.inplace or getattr(self, "editable_mode", False):
            targets.add(BACKEND / "steakhouse")
        for folder in targets:
            folder.mkdir(parents=True, exist_ok=True)
            (folder / RECORD).write_text(json.dumps(record, indent=1) + "\n")
        say(f"compiled {len(SOURCES)} planner modules with mypyc")

    def get_outputs(self) -> list[str]:
        outputs = super().get_outputs()
        if self.extensions:
            outputs.append(str(Path(self.build_lib) / "steakhouse" / RECORD))
        return outputs


class BuildWithData(build_py):
    """build_py that also copies the data folders into the built package (a wheel carries them;
    an editable install reads the repository's own folders instead, see steakhouse/repo.py)."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for name in DATA:
            source = HERE / name
            if not source.is_dir():  # a dependency-only install (the Dockerfile's first layer)
                continue
            target = Path(self.build_lib) / "steakhouse" / DATA_PACKAGE_DIR / name
            shutil.copytree(source, target, dirs_exist_ok=True, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


def extensions() -> list:
    if os.environ.get("STEAKHOUSE_PURE") == "1":
        say("STEAKHOUSE_PURE=1: pure Python, nothing compiled")
        return []
    if not SOURCES:
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        say("mypyc is not installed: pure Python, nothing compiled")
        return []
    cwd = os.getcwd()
    os.chdir(HERE)  # mypyc names each module by its path (backend/ holds no __init__.py)
    try:
        return mypycify(
            ["--config-file", "pyproject.toml", *(f"backend/{s}" for s in SOURCES)],
            opt_level="3",
            group_name="steakhouse_native",
            target_dir="build/mypyc",
        )
    except BaseException as exc:  # mypyc exits on type errors: stay pure Python
        say(f"mypyc could not compile the planner modules ({type(exc).__name__}: {exc}); pure Python")
        remove_old_build()
        return []
    finally:
        os.chdir(cwd)


SOURCES = compiled_sources()
setup(ext_modules=extensions(), cmdclass={"build_ext": NativeBuild, "build_py": BuildWithData})
