"""`--human NAME [--human-param KEY=VALUE]` on `steakhouse simulate`: the human played is in the
JSON rows, greedy is the default, and a bad model or parameter is one clear line and exit 2."""

from __future__ import annotations

import json

import pytest
from steakhouse.cli.main import main


def simulate(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(["simulate", "--layout", "practice", "--runs", "2", *argv])
    except SystemExit as exc:  # argparse refusals
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_the_human_is_named_in_the_rows_and_greedy_by_default(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = simulate(capsys, "--json")
    assert code == 0, err
    default = json.loads(out)
    assert [(r["human"], r["human_params"]) for r in default] == [("greedy", {})] * 2
    code, out, err = simulate(capsys, "--json", "--human", "slow", "--human-param", "k=3")
    assert code == 0, err
    slow = json.loads(out)
    assert [(r["human"], r["human_params"]) for r in slow] == [("slow", {"k": 3})] * 2
    assert [r["digest"] for r in slow] != [r["digest"] for r in default]
    code, out, err = simulate(capsys, "--json", "--human", "forgetful", "--human-param", "forget_after=inf")
    assert code == 0, err
    never = json.loads(out)
    assert [r["human_params"] for r in never] == [{"forget_after": None}] * 2
    assert [r["digest"] for r in never] == [r["digest"] for r in default]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--human", "greddy"], "unknown human model 'greddy' (did you mean 'greedy'?)"),
        (["--human", "epsilon", "--human-param", "eps=0.1"], "no parameter 'eps' (did you mean 'epsilon'?)"),
        (["--human", "slow", "--human-param", "k=0"], "k must be in [1, 100], got 0"),
        (["--human", "slow", "--human-param", "k"], "argument --human-param: expected key=value, got 'k'"),
    ],
)
def test_a_bad_human_is_one_clear_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    code, out, err = simulate(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and "Traceback" not in err


def test_the_table_names_the_human(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = simulate(capsys, "--human", "boltzmann", "--human-param", "tau=2")
    assert code == 0, err
    assert out.splitlines()[-1] == "simulated human: boltzmann(tau=2.0)"


def test_paper_table_plays_the_chosen_human() -> None:
    from steakhouse.agents.humans import make_human
    from steakhouse.domain.layout import resolve_layout
    from steakhouse.sim.experiment import paper_table

    fast = {"n_rollouts": 1, "rollout_depth": 2, "abstract_depth": 3}
    layouts = [resolve_layout("practice")]
    greedy = paper_table(layouts, runs=1, seed=0, params=fast)
    slow = paper_table(layouts, runs=1, seed=0, params=fast, human=make_human("slow", {"k": 3}))
    assert greedy.to_json()["human"] == "greedy" and slow.to_json()["human_params"] == {"k": 3}
    assert [r.digest for r in slow.results] != [r.digest for r in greedy.results]


def test_paper_table_refuses_a_bad_human(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "paper-table", "--runs", "1", "--human", "slo"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "unknown human model 'slo' (did you mean 'slow'?)" in err
