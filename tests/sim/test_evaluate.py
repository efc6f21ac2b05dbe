"""The fixed evaluation protocol: the committed protocol file, the statistics against scipy, and
`steakhouse experiment evaluate` on a small test protocol (its JSON contract, its errors)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats
from steakhouse.cli.main import main
from steakhouse.domain.layout import sim_set
from steakhouse.sim.episode import EpisodeResult
from steakhouse.sim.evaluate import (
    MEASURES,
    Pair,
    compare,
    evaluate,
    evaluate_variants,
    format_evaluation,
    load_protocol,
    planned_episodes,
    summarise_pairs,
)

FAST = {"n_rollouts": 1, "rollout_depth": 2, "abstract_depth": 3}
SMALL = """
[splits]
dev = ["tiny"]
heldout = ["tiny_fresh"]

[sets.tiny]
layouts = ["practice"]
seeds = { start = 0, count = 2 }

[sets.tiny_fresh]
layouts = ["practice"]
seeds = { start = 7, count = 3 }
"""
STAT_KEYS = {"fov_aware", "baseline", "diff_pct", "wilcoxon_p", "t_p", "wins", "losses", "ties"}


@pytest.fixture
def small(tmp_path: Path) -> Path:
    path = tmp_path / "protocol.toml"
    path.write_text(SMALL)
    return path


# --- the protocol file ---------------------------------------------------------------------------


def test_the_committed_protocol_is_the_issues() -> None:
    p = load_protocol()
    sim = sorted(lay.name for lay in sim_set())
    (dev,) = p.split_sets("dev")
    assert sorted(dev.layout_names) == sim and not dev.generator_seeds and (dev.seed, dev.runs) == (0, 10)
    others, fresh, generated = p.split_sets("heldout")
    assert len(others.layout_names) == 3 and not set(others.layout_names) & set(sim)
    assert "practice" not in others.layout_names
    assert sorted(fresh.layout_names) == sim and (fresh.seed, fresh.runs) == (1000, 10)
    assert generated.generator_seeds == tuple(range(1000, 1030)) and generated.runs == 5
    assert [s.name for s in p.split_sets("all")] == [dev.name, others.name, fresh.name, generated.name]
    # dev 6 x 10, held-out 3 x 10 + 6 x 10 + 30 x 5 pairs; two episodes a pair.
    assert planned_episodes(p, "dev") == 2 * 60 and planned_episodes(p, "heldout") == 2 * 240
    assert planned_episodes(p, "heldout", runs=5) == 2 * (15 + 30 + 150)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[splits]\ndev = ['a']\nheldout = ['a']\n", "no \\[sets"),
        ("[splits]\ndev = ['a']\n[sets.a]\nlayouts = ['practice']\nseeds = {start = 0, count = 1}\n", "heldout"),
        ("[splits]\ndev=['a']\nheldout=['b']\n[sets.a]\nlayouts=['practice']\nseeds={start=0, count=1}\n", "undefined"),
        ("[splits]\ndev=['a']\nheldout=['a']\n[sets.a]\nlayouts=['nowhere']\nseeds={start=0, count=1}\n", "nowhere"),
        ("[splits]\ndev=['a']\nheldout=['a']\n[sets.a]\nlayouts=['practice']\nseeds={start=0, count=0}\n", "count"),
        ("[splits]\ndev=['a']\nheldout=['a']\n[sets.a]\nlayouts=['practice']\n", "episode seeds"),
        ("[splits]\ndev=['a']\nheldout=['a']\n[sets.a]\nseeds={start=0, count=1}\n", "no kitchens"),
        (
            "[splits]\ndev=['a']\nheldout=['a']\n[sets.a]\nlayout=['practice']\nseeds={start=0, count=1}\n",
            "unknown keys",
        ),
        ("not toml [", "not valid TOML"),
    ],
)
def test_a_bad_protocol_is_refused_with_its_reason(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_protocol(path)


def test_unknown_split_and_missing_file(tmp_path: Path, small: Path) -> None:
    with pytest.raises(ValueError, match="split must be one of"):
        load_protocol(small).split_sets("test")
    with pytest.raises(ValueError, match="no protocol file"):
        load_protocol(tmp_path / "absent.toml")


# --- the statistics --------------------------------------------------------------------------------


def test_compare_is_scipy_on_the_pairs() -> None:
    rng = np.random.default_rng(3)
    base = rng.integers(180, 260, size=12).astype(float)
    fov = base + rng.integers(-20, 12, size=12)
    fov[0] = base[0]  # one tie
    out = compare(fov.tolist(), base.tolist())
    assert set(out) == STAT_KEYS
    assert out["fov_aware"] == pytest.approx(fov.mean()) and out["baseline"] == pytest.approx(base.mean())
    assert out["diff_pct"] == pytest.approx(100 * (fov.mean() - base.mean()) / base.mean())
    assert out["wilcoxon_p"] == pytest.approx(stats.wilcoxon(fov, base).pvalue)
    assert out["t_p"] == pytest.approx(stats.ttest_rel(fov, base).pvalue)
    d = fov - base
    assert (out["wins"], out["losses"], out["ties"]) == ((d < 0).sum(), (d > 0).sum(), (d == 0).sum())
    assert out["ties"] >= 1


def test_compare_leaves_undefined_tests_undefined() -> None:
    same = compare([3.0, 4.0, 5.0], [3.0, 4.0, 5.0])
    assert same["wilcoxon_p"] is None and same["t_p"] is None and same["ties"] == 3 and same["diff_pct"] == 0
    constant = compare([4.0, 5.0, 6.0], [3.0, 4.0, 5.0])  # no variance in the difference
    assert constant["t_p"] is None and constant["wilcoxon_p"] == pytest.approx(stats.wilcoxon([1, 1, 1]).pvalue)
    one = compare([1.0], [2.0])
    assert one["wilcoxon_p"] is None and one["wins"] == 1
    zero_base = compare([1.0, 0.0], [0.0, 0.0])
    assert zero_base["diff_pct"] is None and zero_base["losses"] == 1


def _ep(layout: str, planner: str, seed: int, t: int, gap: float = 1.0) -> EpisodeResult:
    return EpisodeResult(layout, planner, seed, t, True, t, t, gap, 2, 0, 0, interruptions=t % 3)


def test_kitchens_worse_counts_kitchens_by_their_mean_difference() -> None:
    pairs = [
        # kitchen a: fov_aware worse on one seed, better by more on the other: not worse
        Pair("s", "a", 0, _ep("a", "fov_aware", 0, 110), _ep("a", "baseline", 0, 100)),
        Pair("s", "a", 1, _ep("a", "fov_aware", 1, 80), _ep("a", "baseline", 1, 100)),
        # kitchen b: worse on average
        Pair("s", "b", 0, _ep("b", "fov_aware", 0, 105), _ep("b", "baseline", 0, 100)),
        Pair("t", "b", 5, _ep("b", "fov_aware", 5, 100), _ep("b", "baseline", 5, 100)),
    ]
    out = summarise_pairs(pairs)
    assert out["n_pairs"] == 4 and set(out["measures"]) == set(MEASURES) == set(out["kitchens_worse"])
    assert out["kitchens_worse"]["timesteps"] == 1
    assert out["kitchens_worse"]["kb_gap_mean"] == 0  # equal gaps everywhere
    t = out["measures"]["timesteps"]
    assert (t["wins"], t["losses"], t["ties"]) == (1, 2, 1)
    # actions = robot + human actions, so the paired values are twice the timesteps here
    assert out["measures"]["actions"]["fov_aware"] == pytest.approx(2 * t["fov_aware"])


# --- the command -------------------------------------------------------------------------------------


def test_evaluate_pairs_both_planners_and_matches_scipy(small: Path) -> None:
    ev = evaluate("all", 2, protocol=load_protocol(small), params=FAST)
    assert list(ev.pairs) == ["tiny", "tiny_fresh"]
    assert [(p.layout, p.seed) for p in ev.pairs["tiny_fresh"]] == [("practice", 7), ("practice", 8)]
    for p in ev.pairs["tiny"] + ev.pairs["tiny_fresh"]:
        assert (p.fov_aware.planner, p.baseline.planner) == ("fov_aware", "baseline")
        assert p.fov_aware.seed == p.baseline.seed == p.seed
    data = ev.to_json()
    pooled = [p for ps in ev.pairs.values() for p in ps]
    for m in MEASURES:
        a = [float(getattr(p.fov_aware, m)) for p in pooled]
        b = [float(getattr(p.baseline, m)) for p in pooled]
        assert data["pooled"]["measures"][m] == compare(a, b)
        assert data["pooled"]["measures"][m]["fov_aware"] == pytest.approx(np.mean(a))
    text = format_evaluation(ev)
    assert "pooled" in text and "tiny_fresh" in text and all(m in text for m in MEASURES)


def test_cli_json_contract(small: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["experiment", "evaluate", "--split", "heldout", "--runs", "2", "--protocol", str(small), "--json"]
    for k, v in FAST.items():
        argv += ["--param", f"{k}={v}"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"split", "sets", "pooled"} and data["split"] == "heldout"
    assert list(data["sets"]) == ["tiny_fresh"]
    for summary in [*data["sets"].values(), data["pooled"]]:
        assert set(summary) == {"n_pairs", "measures", "kitchens_worse"} and summary["n_pairs"] == 2
        assert set(summary["measures"]) == set(MEASURES) == set(summary["kitchens_worse"])
        for stat in summary["measures"].values():
            assert set(stat) == STAT_KEYS
            assert stat["wins"] + stat["losses"] + stat["ties"] == 2


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--planner", "nobody"], "unknown planner"),
        (["--param", "n_rolouts=3"], "n_rolouts"),
    ],
)
def test_cli_errors_are_messages(
    small: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    assert main(["experiment", "evaluate", "--split", "dev", "--runs", "1", "--protocol", str(small), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_refuses_a_bad_protocol(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "evaluate", "--split", "dev", "--protocol", str(tmp_path / "none.toml")]) == 2
    assert "no protocol file" in capsys.readouterr().err


def test_variants_share_one_baseline_and_match_evaluate(small: Path) -> None:
    protocol = load_protocol(small)
    plain, stale = evaluate_variants(
        "dev", [("fov_aware", {}), ("fov_aware", {"stale_subtasks": 2})], 2, protocol=protocol, params=FAST
    )
    assert (plain.planner, stale.planner) == ("fov_aware", "fov_aware[stale_subtasks=2]")
    assert plain.to_json() == evaluate("dev", 2, protocol=protocol, params=FAST).to_json()
    for a, b in zip(plain.pairs["tiny"], stale.pairs["tiny"], strict=True):
        assert a.baseline is b.baseline  # one baseline run serves every variant
    with pytest.raises(ValueError, match="no planner variants"):
        evaluate_variants("dev", [], protocol=protocol)


def test_cli_refuses_an_unknown_human(small: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "evaluate", "--split", "dev", "--protocol", str(small), "--human", "nobody"]) == 2
    err = capsys.readouterr().err
    assert "nobody" in err and "Traceback" not in err
