"""Fixtures of the analysis tests (helpers live in helpers.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .helpers import DATA


@pytest.fixture
def md_csv() -> Path:
    return DATA / "maxwell_delaney_12_1.csv"


@pytest.fixture
def md_expected() -> dict:
    return json.loads((DATA / "maxwell_delaney_12_1.expected.json").read_text())
