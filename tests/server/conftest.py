"""Live servers for the websocket tests, on SQLite and PostgreSQL.

`ws_server` is shared by a module's tests (one server per backend): a small study `wstest`
(greedy robot, practice + island kitchens, a 3 s disconnect grace window) at 25 Hz, so a trial
runs long enough to poke at but a bot finishes one in seconds; and `wslimit`, one trial that
ends on a 1.5 s time limit.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.utils.db import fresh_database
from tests.utils.server import LiveServer, live_server

WSTEST = """
slug = "wstest"
title = "websocket test"
tick_hz = 4.0
horizon = 300
disconnect_grace_s = 3
consent = "Test consent."
instructions = "Test instructions."

[factors]
planner = ["greedy"]
layout = ["practice", "island_1"]

[questionnaire]
preset = "none"

[[questionnaire.items]]
id = "fun"
prompt = "Fun?"
min = 1
max = 5

[completion]
code = "WSTEST-OK"
"""
# One trial that ends on its time limit long before its horizon.
WSLIMIT = """
slug = "wslimit"
title = "time limit test"
horizon = 100000
time_limit_s = 1.5
consent = "Test consent."
instructions = "Test instructions."

[factors]
planner = ["greedy"]
layout = ["practice"]

[questionnaire]
preset = "none"

[completion]
code = "WSLIMIT-OK"
"""
TICK_HZ = 25.0
GRACE_S = 3.0


@pytest.fixture(scope="session")
def wstest_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("studies")
    (directory / "wstest.toml").write_text(WSTEST, encoding="utf-8")
    (directory / "wslimit.toml").write_text(WSLIMIT, encoding="utf-8")
    return directory


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def backend(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture(scope="module")
def module_db_url(
    request: pytest.FixtureRequest, backend: str, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    pg = request.getfixturevalue("pg_url") if backend == "postgres" else None
    with fresh_database(backend, tmp_path_factory.mktemp("db"), pg) as url:
        yield url


@pytest.fixture(scope="module")
def ws_server(module_db_url: str, wstest_dir: Path) -> Iterator[LiveServer]:
    with live_server(module_db_url, studies_dir=wstest_dir, tick_hz=TICK_HZ) as server:
        yield server


@pytest.fixture
def fresh_db_url(request: pytest.FixtureRequest, backend: str, tmp_path: Path) -> Iterator[str]:
    pg = request.getfixturevalue("pg_url") if backend == "postgres" else None
    with fresh_database(backend, tmp_path, pg) as url:
        yield url
