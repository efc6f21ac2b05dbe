"""`steakhouse simulate`: the JSON contract, the table, and clean refusals of bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from steakhouse.cli.main import main
from steakhouse.cli.simulate import parse_param
from steakhouse.domain.layout import sim_set

REPO = Path(__file__).resolve().parents[2]
CONTRACT_KEYS = {
    "layout",
    "planner",
    "seed",
    "timesteps",
    "robot_actions",
    "human_actions",
    "completed",
    "kb_gap_mean",
    "decision_ms_p50",
    "decision_ms_p95",
    "actions",
    "interruptions",
    "redundant_actions",
}


def simulate(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(["simulate", *argv])
    except SystemExit as exc:  # argparse refusals
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_json_lists_one_object_per_episode_with_the_contract_keys(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = simulate(
        capsys, "--layout", "practice", "--planner", "greedy", "--runs", "3", "--seed", "7", "--json"
    )
    assert code == 0, err
    rows = json.loads(out)
    assert isinstance(rows, list) and len(rows) == 3
    assert all(set(r) >= CONTRACT_KEYS for r in rows)
    assert [r["seed"] for r in rows] == [7, 8, 9]
    assert {r["layout"] for r in rows} == {"practice"} and {r["planner"] for r in rows} == {"greedy"}
    for r in rows:
        assert isinstance(r["completed"], bool) and r["completed"]
        assert isinstance(r["timesteps"], int) and 0 < r["timesteps"] <= 250
        assert 0 < r["decision_ms_p50"] <= r["decision_ms_p95"]  # timed with the real clock
        assert r["kb_delay"] == 3 and r["fov_degrees"] == 120.0 and r["horizon"] == 250
        assert r["actions"] == r["robot_actions"] + r["human_actions"]
        assert 0 <= r["redundant_actions"] <= r["human_actions"] and r["interruptions"] >= 0
    assert err == ""  # no progress bar when stderr is not a terminal


def test_layout_all_is_the_sim_set_and_paths_work(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = simulate(capsys, "--layout", "all", "--runs", "1", "--json", "--horizon", "20")
    assert code == 0
    rows = json.loads(out)
    assert [r["layout"] for r in rows] == [lay.name for lay in sim_set()]
    assert all(r["timesteps"] == 20 and not r["completed"] and r["horizon"] == 20 for r in rows)
    path = str(REPO / "layouts" / "practice.toml")
    code, out, _ = simulate(capsys, "--layout", path, "--layout", "practice", "--json")
    assert code == 0 and [r["layout"] for r in json.loads(out)] == ["practice"]  # one layout, once


def test_options_are_passed_through(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = simulate(
        capsys,
        *("--layout", "practice", "--json", "--fov", "360", "--kb-delay", "1", "--fov-range", "4"),
        *("--occlusion", "--perfect-human", "--seed", "3"),
    )
    assert code == 0
    (row,) = json.loads(out)
    assert (row["fov_degrees"], row["kb_delay"], row["fov_range"], row["occlusion"]) == (360.0, 1, 4.0, True)
    assert row["perfect_human"] is True and row["kb_gap_mean"] == 0 and row["seed"] == 3


def test_same_seed_same_output(capsys: pytest.CaptureFixture[str]) -> None:
    runs = []
    for _ in range(2):
        code, out, _ = simulate(capsys, "--layout", "island_2", "--runs", "2", "--seed", "11", "--json")
        assert code == 0
        runs.append([(r["digest"], r["timesteps"], r["kb_gap_mean"]) for r in json.loads(out)])
    assert runs[0] == runs[1]


def test_table_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = simulate(capsys, "--layout", "practice", "--layout", "island_1", "--runs", "2")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split() == [
        "layout",
        "planner",
        "runs",
        "timesteps",
        "actions",
        "completed",
        "kb",
        "gap",
        "interruptions",
        "decision",
        "ms",
        "p50/p95",
    ]
    body, footer = lines[2 : lines.index("")], lines[lines.index("") + 1 :]
    assert [line.split()[0] for line in body] == ["practice", "island_1", "all"]
    assert all("100%" in line and " ± " in line for line in body)
    assert footer == ["simulated human: greedy"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--layout", "nowhere"], "unknown layout 'nowhere'; known:"),
        (["--layout", "missing.toml"], "no such layout file: missing.toml"),
        (["--layout", "practice", "--planner", "magic"], "unknown planner 'magic'; known: greedy"),
        (["--layout", "practice", "--param", "depth=3"], "planner 'greedy' takes no parameters, got ['depth']"),
        (["--layout", "practice", "--param", "depth"], "argument --param: expected key=value, got 'depth'"),
        (["--layout", "practice", "--runs", "0"], "argument --runs: must be at least 1, got 0"),
        (["--layout", "practice", "--runs", "many"], "argument --runs: expected a whole number, got 'many'"),
        (["--layout", "practice", "--seed", "-1"], "argument --seed: must not be negative, got -1"),
        (["--layout", "practice", "--fov", "400"], "fov degrees must be in (0, 360], got 400.0"),
        (["--layout", "practice", "--fov-range", "-2"], "fov range must be positive, got -2.0"),
        (["--layout", "practice", "--kb-delay", "0"], "argument --kb-delay: must be at least 1, got 0"),
        (["--layout", "practice", "--budget", "0"], "budget must be positive, got 0.0"),
        ([], "the following arguments are required: --layout"),
    ],
)
def test_bad_input_is_one_clear_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    code, out, err = simulate(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and "Traceback" not in err


def test_an_invalid_layout_file_lists_its_problems(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('grid = """\nXMOPBWDSX\nX1  Q  2X\nXXXXXXXXX\n"""\n')
    code, _, err = simulate(capsys, "--layout", str(bad))
    assert code == 2
    assert f"{bad}:row 2:col 5: unknown character 'Q'" in err


@pytest.mark.parametrize(
    ("text", "pair"),
    [
        ("depth=3", ("depth", 3)),
        ("gamma=0.95", ("gamma", 0.95)),
        ("fov_aware=true", ("fov_aware", True)),
        ("fov_aware=False", ("fov_aware", False)),
        ("mode=fast", ("mode", "fast")),
        (" key = spaced ", ("key", "spaced")),
        ("expr=a=b", ("expr", "a=b")),
        ("empty=", ("empty", "")),
        ("n=1e3", ("n", 1000.0)),
    ],
)
def test_parse_param(text: str, pair: tuple[str, object]) -> None:
    key, value = parse_param(text)
    assert (key, value) == pair and type(value) is type(pair[1])


def test_installed_script_json_and_refusal() -> None:
    exe = str(Path(sys.executable).with_name("steakhouse"))
    ok = subprocess.run(
        [exe, "simulate", "--layout", "practice", "--runs", "2", "--seed", "1", "--json"],
        capture_output=True,
        text=True,
    )
    assert ok.returncode == 0, ok.stderr
    assert [r["seed"] for r in json.loads(ok.stdout)] == [1, 2]
    bad = subprocess.run([exe, "simulate", "--layout", "practice", "--planner", "nope"], capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown planner 'nope'" in bad.stderr and "Traceback" not in bad.stderr
    assert bad.stdout == ""


def test_progress_bar_only_on_a_terminal() -> None:
    import fcntl
    import os
    import pty
    import struct
    import termios

    exe = str(Path(sys.executable).with_name("steakhouse"))
    leader, follower = pty.openpty()
    # A fresh pty is 0x0 characters, and tqdm draws nothing into zero columns: give it a size.
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    try:
        proc = subprocess.run(
            [exe, "simulate", "--layout", "practice", "--runs", "3"], stdout=subprocess.PIPE, stderr=follower, text=True
        )
        os.close(follower)
        chunks = []
        while True:
            try:
                chunk = os.read(leader, 4096)
            except OSError:  # the pty is drained once the child has gone
                break
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(leader)
    terminal = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 0
    assert "/3 [" in terminal and "episode/s" in terminal  # tqdm's bar went to the terminal
    assert "practice" in proc.stdout and "episode/s" not in proc.stdout  # the table alone on stdout
