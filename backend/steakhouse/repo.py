"""Where the shipped data is found: the layouts, the studies, the browser pages, the migrations.

An installed package (a wheel) carries them as package data under `steakhouse/_data/`
(setup.py copies the repository's top-level folders there at build time) and they are read
through importlib.resources; a clone or an editable install has no `_data/` and reads the
repository's own folders. A lab adds its own layouts with `--layouts-dir` or
STEAKHOUSE_LAYOUTS_DIR (added to the shipped ones, see `layout_dirs`); its own studies,
browser pages or migrations replace the shipped ones through the server's settings
(server/settings.py: STEAKHOUSE_STUDIES_DIR, ...).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

# backend/steakhouse/repo.py -> the repository (meaningful in a clone only)
REPO_ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ("layouts", "studies", "frontend", "migrations")  # setup.py ships these folders
DATA_PACKAGE_DIR = "_data"
LAYOUTS_ENV = "STEAKHOUSE_LAYOUTS_DIR"


def shipped_dir(name: str) -> Path:
    """The folder `name` (one of SHIPPED) as installed with the package, else the clone's."""
    packaged = resources.files("steakhouse").joinpath(DATA_PACKAGE_DIR).joinpath(name)
    # A wheel installs unpacked, so the package data are plain files (a Path) there.
    if isinstance(packaged, Path) and packaged.is_dir():
        return packaged
    return REPO_ROOT / name


LAYOUTS_DIR = shipped_dir("layouts")
STUDIES_DIR = shipped_dir("studies")
FRONTEND_DIR = shipped_dir("frontend")
MIGRATIONS_DIR = shipped_dir("migrations")


def layout_dirs(extra: Path | str | None = None, environ: dict[str, str] | None = None) -> list[Path]:
    """The folders layouts are read from: the shipped ones first, then a lab's own from
    STEAKHOUSE_LAYOUTS_DIR and `extra` (a `--layouts-dir`), each folder once."""
    env = os.environ if environ is None else environ
    dirs = [LAYOUTS_DIR]
    for label, folder in ((f"{LAYOUTS_ENV}=", env.get(LAYOUTS_ENV) or None), ("", extra)):
        if folder is None:
            continue
        path = Path(folder)
        if not path.is_dir():
            raise FileNotFoundError(f"layouts folder {label}{folder} does not exist")
        if all(path.resolve() != d.resolve() for d in dirs):
            dirs.append(path)
    return dirs
