"""The engine (domain, perception, agents, sim) never imports the web, the database or the clock.

Two checks: a scan of every engine source file's import statements (catches `import time`
anywhere, even inside a function), and a fresh interpreter importing the whole engine, which
must not pull in any web or database package transitively.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import steakhouse

PACKAGE = Path(steakhouse.__file__).parent
ENGINE = ("domain", "perception", "agents", "sim", "envs")
# The clock and the stdlib RNG are banned outright: time comes from the caller, randomness from
# domain/seeding.py. Web and database packages, and the layers above the engine, likewise.
FORBIDDEN = {
    "time",
    "datetime",
    "random",
    "fastapi",
    "starlette",
    "uvicorn",
    "websockets",
    "httpx",
    "requests",
    "sqlalchemy",
    "alembic",
    "psycopg",
    "sqlite3",
    "pydantic_settings",
    "steakhouse.server",
    "steakhouse.store",
    "steakhouse.study",
    "steakhouse.analysis",
    "steakhouse.cli",
}
WEB_AND_DB = sorted(m for m in FORBIDDEN if m not in ("time", "datetime", "random"))


def engine_files() -> list[Path]:
    return sorted(p for part in ENGINE for p in (PACKAGE / part).rglob("*.py"))


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", None) == "__import__"
            and node.args
            and isinstance(node.args[0], ast.Constant)
        ):
            found.add(str(node.args[0].value))
    return found


def banned(module: str) -> bool:
    return any(module == f or module.startswith(f + ".") for f in FORBIDDEN)


def test_scan_finds_imports_wherever_they_are(tmp_path: Path) -> None:
    sample = tmp_path / "sample.py"
    sample.write_text("import os\ndef f():\n    from time import perf_counter\n    import datetime as dt\n")
    assert imported_modules(sample) == {"os", "time", "datetime"}
    assert banned("time") and banned("sqlalchemy.orm") and not banned("timeit") and not banned("steakhouse.sim")


def test_engine_sources_import_no_web_db_or_clock_module() -> None:
    files = engine_files()
    assert len(files) >= 15
    offenders = {
        str(path.relative_to(PACKAGE)): sorted(m for m in imported_modules(path) if banned(m)) for path in files
    }
    assert {k: v for k, v in offenders.items() if v} == {}


def test_importing_the_engine_loads_no_web_or_db_package() -> None:
    modules = [
        f"steakhouse.{p.relative_to(PACKAGE).with_suffix('').as_posix().replace('/', '.')}".removesuffix(".__init__")
        for p in engine_files()
    ]
    script = (
        "import importlib, json, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "import steakhouse.agents.registry as r; r.planner_names()\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    loaded = json.loads(out.stdout)
    leaked = sorted(m for m in loaded if any(m == w or m.startswith(w + ".") for w in WEB_AND_DB))
    assert leaked == []
