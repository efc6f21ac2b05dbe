"""Schemathesis over the server's own OpenAPI, against a real server: no 5xx, every status code
and body as documented, negative data refused, unknown methods 405 with `Allow`.

Three runs of the `st` CLI (pinned in the dev dependencies): without a token, with the admin
token, with a participant's token. Bounded (`--max-examples`, a fixed seed) so the whole module
stays well under two minutes on a quiet machine.
"""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.server.wsclient import enter_and_consent
from tests.utils.db import fresh_database
from tests.utils.server import LiveServer, live_server

ST = Path(sys.executable).with_name("st")
MAX_EXAMPLES = 8
SEED = 20261215

# A 413 is a right answer to a schema-violating body (one over the route's limit), and a 5xx
# never is (stricter than schemathesis' default). Some operations check their input against
# the data, beyond what a schema can say: a study config (every problem listed as 422), the
# analysis of a study without finished trials or of a column the data lacks, a pilot's human model
# and population (trait names the model must know); a schema-valid
# request refused with 422 is right there.
CONFIG = r"""
[checks.negative_data_rejection]
expected-statuses = [400, 401, 403, 404, 405, 406, 409, 413, 415, 422, 428, 429]

[[operations]]
include-path-regex = "^/api/admin/studies/\\{slug\\}(/analysis.*|/pilots)?$"
checks.positive_data_acceptance.expected-statuses = ["2XX", 401, 403, 404, 409, 422, 429]
"""


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    with fresh_database("sqlite", tmp_path_factory.mktemp("schemathesis")) as url, live_server(url) as live:
        yield live


def run_schemathesis(live: LiveServer, tmp_path: Path, *headers: str) -> None:
    config = tmp_path / "schemathesis.toml"
    config.write_text(CONFIG, encoding="utf-8")
    args = [str(ST), "--config-file", str(config), "run", f"{live.base_url}/openapi.json"]
    args += ["--checks", "all", "--max-examples", str(MAX_EXAMPLES), "--seed", str(SEED), "--workers", "1"]
    args += ["--request-timeout", "30", "--no-color", "--warnings", "off"]
    for header in headers:
        args += ["--header", header]
    done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    report = done.stdout + done.stderr
    # Failure reports quote whole generated bodies (megabytes): keep each line short.
    assert done.returncode == 0, "\n".join(line[:300] for line in report.splitlines()[-300:])
    assert "0 generated" not in report, report[-3000:]
    log = live.log_text()
    assert "Traceback" not in log and not re.search(r'HTTP/1\.1" 5\d\d', log), log[-5000:]


def test_without_a_token(server: LiveServer, tmp_path: Path) -> None:
    run_schemathesis(server, tmp_path)


def test_with_the_admin_token(server: LiveServer, tmp_path: Path) -> None:
    run_schemathesis(server, tmp_path, f"Authorization: Bearer {server.admin_token}")


def test_with_a_participant_token(server: LiveServer, tmp_path: Path) -> None:
    entry = enter_and_consent(server, "demo", "schemathesis-participant")
    run_schemathesis(server, tmp_path, f"Authorization: Bearer {entry['token']}")
