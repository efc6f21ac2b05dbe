"""The repository's folders (the package is installed editable from backend/): the one place the
repository root is computed. Settings (server/settings.py) may point the server elsewhere."""

from __future__ import annotations

from pathlib import Path

# backend/steakhouse/repo.py -> the repository
REPO_ROOT = Path(__file__).resolve().parents[2]
LAYOUTS_DIR = REPO_ROOT / "layouts"
STUDIES_DIR = REPO_ROOT / "studies"
FRONTEND_DIR = REPO_ROOT / "frontend"
MIGRATIONS_DIR = REPO_ROOT / "migrations"
