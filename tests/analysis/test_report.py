"""The report renderers: same content in Markdown and HTML, escaped, with one PNG per DV."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
from steakhouse.analysis import AnalysisSpec, run
from steakhouse.analysis.plot import interaction_png
from steakhouse.analysis.report import fmt, fmt_p, write_report

from .helpers import trials_frame


def test_names_that_could_break_markup_are_escaped(tmp_path: Path) -> None:
    data = trials_frame(n_subjects=4)
    data = data.rename(columns={"kb_gap_mean": "gap <b>|x|</b>"})
    data["planner"] = data["planner"].replace({"baseline": "base|line"})
    analysis = run(data, AnalysisSpec(dvs=["gap <b>|x|</b>"], within=["planner", "layout"]))
    files = write_report(analysis, tmp_path, "trials <1>.csv")
    page = files.html.read_text(encoding="utf-8")
    assert "<b>" not in page and "&lt;b&gt;" in page
    markdown = files.markdown.read_text(encoding="utf-8")
    assert "base\\|line" in markdown  # a pipe inside a cell must not split the table
    (image,) = files.images.values()
    assert image.name == "gap_b_x_b_interaction.png"
    assert image.exists()


def test_one_factor_and_three_factor_plots_render(tmp_path: Path) -> None:
    data = trials_frame(n_subjects=5, repeats=2)
    data = data[data["practice"] == "false"].copy()
    # Each cell's two trials become the two levels of a third factor.
    data["block"] = data.groupby(["participant_id", "planner", "layout"]).cumcount()
    one = run(data, AnalysisSpec(dvs=["kb_gap_mean"], within=["planner"]))
    three = run(data, AnalysisSpec(dvs=["kb_gap_mean"], within=["planner", "layout", "block"]))
    for name, analysis in (("one", one), ("three", three)):
        path = tmp_path / f"{name}.png"
        path.write_bytes(interaction_png(analysis.cells["kb_gap_mean"]))
        assert matplotlib.image.imread(path).shape[2] in (3, 4)
    assert len(three.results["kb_gap_mean"].effects) == 7


def test_number_formatting() -> None:
    assert fmt(None) == "—" and fmt_p(None) == "—"
    assert fmt(2.0) == "2" and fmt(33.765957) == "33.766" and fmt(0.00012) == "1.20e-04"
    assert fmt_p(0.0002559736) == "0.000256" and fmt_p(0.0) == "< 1e-16"
