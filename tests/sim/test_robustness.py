"""`experiment robustness`: the held-out kitchens, the rows and their paired measures, the figure
and the CLI contract, on tiny runs (cheap planner settings, one or two kitchens)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from steakhouse.analysis.robustness_plot import write_robustness_plot
from steakhouse.cli.main import main
from steakhouse.domain.layout import resolve_layout
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.robustness import MEASURES, SWEEPS, Kitchen, Sweep, heldout_kitchens, measure_row, robustness

FAST = {"n_rollouts": 1, "rollout_depth": 2, "abstract_depth": 3}


def test_the_heldout_kitchens_are_the_protocols(tmp_path: Path) -> None:
    kitchens = heldout_kitchens()
    names = [k.layout.name for k in kitchens]
    assert names[:3] == ["island_3", "peninsula_1", "u_shaped_1"]
    assert names[3:] == [f"generated_{s}" for s in range(1000, 1010)]
    assert {k.first_seed for k in kitchens} == {1000}
    missing = heldout_kitchens(tmp_path / "none.toml", generated=2)
    assert [k.layout.name for k in missing] == [*names[:3], "generated_1000", "generated_1001"]


def test_a_sweep_varies_one_parameter_and_holds_the_others() -> None:
    specs = {s.param: [s.spec(v).params_dict for v in s.levels] for s in SWEEPS if s.human == "mismatch"}
    assert [p["fov_degrees"] for p in specs["kb_delay"]] == [120.0] * 3
    assert [p["kb_delay"] for p in specs["fov_degrees"]] == [3] * 3
    assert all(len(s.levels) >= 3 for s in SWEEPS) and len({s.human for s in SWEEPS}) >= 5


def _ep(planner: str, seed: int, timesteps: int) -> EpisodeResult:
    return EpisodeResult("k", planner, seed, timesteps, True, 0, 0, 1.0, 1, 0, 0, interruptions=2)


def test_measure_row_pairs_by_kitchen_and_seed() -> None:
    results = [_ep("fov_aware", s, 90 + s) for s in range(6)] + [_ep("baseline", s, 100 + 2 * s) for s in range(6)]
    row = measure_row(results, "timesteps")
    assert row["fov_aware"] == pytest.approx(92.5) and row["baseline"] == pytest.approx(105.0)
    assert row["diff_pct"] == pytest.approx(100 * (92.5 - 105.0) / 105.0)
    assert 0 < row["p"] < 0.05
    assert measure_row(results, "interruptions")["p"] is None  # every pair ties


def test_rows_start_with_the_greedy_reference_and_pair_both_planners(tmp_path: Path) -> None:
    sweeps = [Sweep("epsilon", "epsilon", (0.5,), "0"), Sweep("mismatch", "kb_delay", (10,), "3")]
    data = robustness(2, sweeps=sweeps, kitchens=[Kitchen(resolve_layout("practice"), 0)], params=FAST)
    assert [(r["human"], r["param"], r["level"]) for r in data["rows"]] == [
        ("greedy", None, None),
        ("epsilon", "epsilon", 0.5),
        ("mismatch", "kb_delay", 10),
    ]
    assert data["episodes"] == 3 * 2 * 2 and data["kitchens"] == ["practice"]
    for row in data["rows"]:
        assert row["n_pairs"] == 2 and set(row["measures"]) == set(MEASURES)
        for m in row["measures"].values():
            assert set(m) == {"fov_aware", "baseline", "diff_pct", "p"}
            assert m["p"] is None or 0.0 <= m["p"] <= 1.0
    assert data["rows"][1]["measures"] != data["rows"][0]["measures"]  # the random errands show
    written = write_robustness_plot(data, tmp_path / "img" / "robustness")
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and b"<svg" in written[1].read_bytes()


def test_cli_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["experiment", "robustness", "--runs", "1", "--kitchens", "1", "--model", "epsilon", "--json"]
    for k, v in FAST.items():
        argv += ["--param", f"{k}={v}"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["level"] for r in data["rows"]] == [None, 0.1, 0.25, 0.5]
    for row in data["rows"]:
        assert {"human", "param", "level", "measures"} <= set(row)
        assert set(row["measures"]) == {"timesteps", "kb_gap_mean", "interruptions"}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--model", "nobody"], "no robustness sweep for human 'nobody'; known: boltzmann"),
        (["--param", "n_rollouts=0"], "n_rollouts"),
    ],
)
def test_cli_refuses_bad_input(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    assert main(["experiment", "robustness", "--runs", "1", "--kitchens", "1", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and message in err and "Traceback" not in err
