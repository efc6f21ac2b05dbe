"""A normal (non-editable) install works: a wheel built from the tree, installed into a fresh
venv outside it, finds its layouts, studies, pages and migrations as package data.

The wheel is built pure Python (STEAKHOUSE_PURE=1: no mypyc compile, which would take minutes on
a small machine; the compiled modules are the same sources). The fresh venv reuses this
interpreter's installed dependencies through a path entry (a `.pth` line: the site folder's own
.pth files, the editable install's among them, are not processed), so the `steakhouse` package
can only come from the wheel; the test checks that it does.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from steakhouse.cli.cluster import stop_process

from tests.envs.test_readme_example import readme_env_example
from tests.utils.server import _wait_for_start

REPO = Path(__file__).resolve().parents[1]
# What the wheel is built from (as in a clean clone: no build outputs, no caches).
SOURCES = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "alembic.ini")
FOLDERS = ("backend", "layouts", "studies", "frontend", "migrations")
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.so", "_native.json", "*.egg-info")

pytestmark = pytest.mark.timeout(600)


def _clean_env(venv: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("STEAKHOUSE_", "PYTHON", "VIRTUAL_ENV"))}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONNOUSERSITE"] = "1"
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, Path, dict[str, str]]]:
    """(venv, a working folder outside the tree, the environment to run in)."""
    root = tmp_path_factory.mktemp("wheel")
    src = root / "src"
    src.mkdir()
    for name in SOURCES:
        shutil.copy2(REPO / name, src / name)
    for name in FOLDERS:
        shutil.copytree(REPO / name, src / name, ignore=IGNORE)
    build_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"STEAKHOUSE_PURE": "1"}
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(root / "dist"), str(src)],
        check=True,
        env=build_env,
        cwd=root,
        timeout=480,
    )
    (wheel,) = (root / "dist").glob("steakhouse-*.whl")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    site = Path(
        subprocess.run(
            [str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    (site / "_reuse_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(venv / "bin" / "python"),
            "install",
            "--no-deps",
            "--no-index",
            "-q",
            str(wheel),
        ],
        check=True,
        env=build_env,
        timeout=300,
    )
    work = root / "work"
    work.mkdir()
    yield venv, work, _clean_env(venv)
    shutil.rmtree(src, ignore_errors=True)


def test_the_package_comes_from_the_wheel_with_its_data(installed: tuple[Path, Path, dict[str, str]]) -> None:
    venv, work, env = installed
    probe = (
        "import json, steakhouse, steakhouse.repo as r; "
        "print(json.dumps({'pkg': steakhouse.__file__, 'dirs': [str(getattr(r, n)) for n in "
        "('LAYOUTS_DIR', 'STUDIES_DIR', 'FRONTEND_DIR', 'MIGRATIONS_DIR')]}))"
    )
    done = subprocess.run(
        [str(venv / "bin" / "python"), "-c", probe], cwd=work, env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout)
    assert Path(found["pkg"]).is_relative_to(venv), found["pkg"]
    for folder in found["dirs"]:
        assert Path(folder).is_relative_to(venv) and Path(folder).is_dir(), folder


def test_the_readme_env_example_runs_from_the_wheel(installed: tuple[Path, Path, dict[str, str]]) -> None:
    venv, work, env = installed
    done = subprocess.run(
        [str(venv / "bin" / "python"), "-c", readme_env_example()],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.rstrip().endswith(" ticks"), done.stdout


def test_simulate_finds_the_shipped_layouts_and_a_labs_own(installed: tuple[Path, Path, dict[str, str]]) -> None:
    venv, work, env = installed
    cli = str(venv / "bin" / "steakhouse")
    done = subprocess.run(
        [cli, "simulate", "--layout", "island_1", "--json"], cwd=work, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    (episode,) = json.loads(done.stdout)
    assert episode["layout"] == "island_1" and episode["completed"]
    # A lab's own layout folder adds to the shipped ones (by flag and by environment variable).
    own = work / "own_layouts"
    own.mkdir(exist_ok=True)
    text = (REPO / "layouts" / "practice.toml").read_text()
    (own / "mine.toml").write_text(text.replace('name = "practice"', 'name = "mine"'))
    for extra, extra_env in (["--layouts-dir", str(own)], {}), ([], {"STEAKHOUSE_LAYOUTS_DIR": str(own)}):
        done = subprocess.run(
            [cli, "simulate", "--layout", "mine", "--layout", "practice", "--json", *extra],
            cwd=work,
            env=env | extra_env,
            capture_output=True,
            text=True,
        )
        assert done.returncode == 0, done.stderr
        assert [e["layout"] for e in json.loads(done.stdout)] == ["mine", "practice"]
    missing = subprocess.run(
        [cli, "simulate", "--layout", "mine", "--layouts-dir", str(work / "nowhere")],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
    )
    assert missing.returncode == 2 and "does not exist" in missing.stderr, missing.stderr


def test_serve_migrates_loads_the_shipped_studies_and_serves_its_pages(
    installed: tuple[Path, Path, dict[str, str]],
) -> None:
    venv, work, env = installed
    log_path = work / "serve.log"
    args = [str(venv / "bin" / "steakhouse"), "serve", "--port", "0", "--data-dir", str(work / "data")]
    with log_path.open("wb") as log:
        proc = subprocess.Popen(
            args,
            cwd=work,
            env=env | {"PYTHONUNBUFFERED": "1", "STEAKHOUSE_ADMIN_TOKEN": "t" * 32},
            stdout=log,
            stderr=subprocess.STDOUT,
        )
    try:
        base = _wait_for_start(proc, log_path, 90.0)
        with httpx.Client(base_url=base, timeout=30) as http:
            assert http.get("/healthz").json()["status"] == "ok"
            studies = http.get("/api/admin/studies", headers={"Authorization": "Bearer " + "t" * 32}).json()
            assert "paper_2x2" in json.dumps(studies)  # the shipped studies were loaded
            page = http.get("/study/demo")
            assert page.status_code == 200 and "<html" in page.text.lower()
            assert http.get("/static/js/participant/main.js").status_code == 200
    finally:
        stop_process(proc)
