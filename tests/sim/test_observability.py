"""sim/observability.py: the static score from the one visibility function, the fit, and a short
study end to end (three kitchens, short episodes) through the CLI's JSON."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from steakhouse.analysis.regression_plot import write_observability_plot
from steakhouse.cli.main import main
from steakhouse.domain.layout import generate_layout, resolve_layout
from steakhouse.domain.state import FACINGS
from steakhouse.perception.fov import FovConfig, fov_table
from steakhouse.sim.observability import (
    fit,
    format_study,
    observability,
    observability_study,
    pose_scores,
    seen_share,
    station_tiles,
    tile_scores,
)


def test_tile_score_is_the_share_of_facing_station_pairs_in_the_cone() -> None:
    layout = resolve_layout("u_shaped_3")
    table = fov_table(layout, FovConfig())
    stations = station_tiles(layout)
    assert len(stations) == 7  # one of each station in this kitchen
    pos = (5, 4)
    seen = [table.visible(pos, f, s) for f in FACINGS for s in stations]
    assert tile_scores(layout)[pos] == pytest.approx(sum(seen) / len(seen))
    # Facing up from the middle of the ∩, the top row of stations is in view; facing down, none of them.
    assert all(table.visible(pos, (0, -1), s) for s in stations if s[1] == 1)
    assert not any(table.visible(pos, (0, 1), s) for s in stations if s[1] == 1)


def test_a_full_circle_sees_everything_and_a_narrow_cone_less() -> None:
    layout = resolve_layout("island_1")
    assert observability(layout, fov=FovConfig(degrees=360)) == pytest.approx(1.0)
    assert observability(layout, fov=FovConfig(degrees=30)) < observability(layout) < 1.0


def test_visits_weight_the_tiles() -> None:
    layout = resolve_layout("island_1")
    scores = tile_scores(layout)
    lo, hi = min(scores, key=scores.__getitem__), max(scores, key=scores.__getitem__)
    assert observability(layout, {hi: 1}) == pytest.approx(scores[hi])
    assert observability(layout, {lo: 3, hi: 1}) == pytest.approx((3 * scores[lo] + scores[hi]) / 4)
    assert observability(layout) == pytest.approx(np.mean(list(scores.values())))


def test_seen_share_weights_the_poses_the_human_had() -> None:
    layout = resolve_layout("u_shaped_3")
    poses = pose_scores(layout)
    up, down = ((5, 4), (0, -1)), ((5, 4), (0, 1))
    assert poses[up] > poses[down]
    assert seen_share(layout, {up: 1}) == pytest.approx(poses[up])
    assert seen_share(layout, {up: 1, down: 3}) == pytest.approx((poses[up] + 3 * poses[down]) / 4)
    # The tile's static score is its poses' mean.
    assert tile_scores(layout)[(5, 4)] == pytest.approx(np.mean([poses[((5, 4), f)] for f in FACINGS]))
    with pytest.raises(ValueError, match="no poses"):
        seen_share(layout, {})


def test_fit_recovers_a_known_line_and_its_interval_covers_it() -> None:
    rng = np.random.default_rng(3)
    x = np.linspace(0.2, 0.5, 40)
    y = 2.0 - 5.0 * x + rng.normal(0, 0.1, x.size)
    f = fit(x.tolist(), y.tolist(), "m")
    assert f.n == 40 and f.slope_ci[0] < -5.0 < f.slope_ci[1]
    assert f.slope == pytest.approx(-5.0, abs=0.5) and f.slope_p < 1e-6
    flat = fit(x.tolist(), rng.normal(0, 1, x.size).tolist())
    assert flat.slope_ci[0] < 0 < flat.slope_ci[1]
    same = fit(x.tolist(), [1.5] * x.size)
    assert (same.slope, same.slope_p, same.intercept) == (0.0, 1.0, 1.5)
    with pytest.raises(ValueError, match="at least 3"):
        fit([0.1, 0.2], [1.0, 2.0])


def test_study_pairs_by_seed_on_the_decided_kitchens() -> None:
    study = observability_study(3, 2, horizon=15)
    assert [k.generator_seed for k in study.kitchens] == [2000, 2001, 2002]
    assert [k.layout for k in study.kitchens] == [generate_layout(s).name for s in (2000, 2001, 2002)]
    for k in study.kitchens:
        assert 0.0 < k.observability < 1.0 and 0.0 < k.observability_floor < 1.0 and 0.0 <= k.seen <= 1.0
        for m, adv in k.advantage.items():
            assert adv == pytest.approx(k.means["baseline"][m] - k.means["fov_aware"][m])
    assert set(study.fits) == set(study.fits_seen) == {"timesteps", "kb_gap_mean", "interruptions"}
    assert study.to_json()["episode_seeds"] == [0, 1]
    assert "advantage ~ seen share" in format_study(study)


def test_plot_writes_png_and_svg(tmp_path: Path) -> None:
    study = observability_study(3, 1, horizon=10)
    written = write_observability_plot(study, tmp_path / "obs")
    assert [p.name for p in written] == ["obs.png", "obs.svg"]
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and b"<svg" in written[1].read_bytes()[:500]


def test_cli_refusals(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "observability", "--kitchens", "2"]) == 2
    assert "at least 3 kitchens" in capsys.readouterr().err
    assert main(["experiment", "observability", "--kitchens", "3", "--fov-planner", "nope"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err
    assert main(["experiment", "observability", "--kitchens", "3", "--kitchen-seed", "-1"]) == 2
    assert "non-negative" in capsys.readouterr().err
