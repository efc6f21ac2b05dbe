"""The dashboard's analysis of a live study: trials.csv rows → repeated-measures ANOVA.

Same rows as the trials.csv export, with the filters a live study needs said in the notes:
excluded participants left out, trials not done treated as missing cells, and (by default)
participants who lack a cell dropped and listed rather than refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd
from sqlalchemy.orm import Session

from steakhouse.analysis import Analysis, AnalysisSpec, run
from steakhouse.server.services.exports import export_context
from steakhouse.store.export import trial_rows
from steakhouse.store.export_columns import ExportContext
from steakhouse.store.models import Study
from steakhouse.study.config import StudyConfig

# What the dashboard analyses unless asked otherwise: the paper's two DVs, and the study's
# within-subject factors that vary (planner, layout, and the view when `factors.view` has
# several levels; see `default_within`), planner × layout when none does.
DEFAULT_DVS: tuple[str, ...] = ("kb_gap_mean", "interruptions")
DEFAULT_WITHIN: tuple[str, ...] = ("planner", "layout")


def default_within(config: StudyConfig | None) -> list[str]:
    """The study's within-subject factors with two or more levels, as trials.csv columns."""
    if config is None:
        return list(DEFAULT_WITHIN)
    factors = {"planner": config.factors.planner, "layout": config.factors.layout, "view": config.factors.view or ()}
    varied = [name for name, levels in factors.items() if len(levels) > 1]
    # Nothing varies: ask for planner x layout anyway, and the analysis says why it cannot run.
    return varied or list(DEFAULT_WITHIN)


def default_between(config: StudyConfig | None, within: list[str]) -> list[str]:
    """The study's between-subject factors with two or more levels (the view, when
    `[between] view` lists several), unless asked for as a within factor."""
    if config is None or config.between is None:
        return []
    return ["view"] if len(config.between.view) > 1 and "view" not in within else []


@dataclass(frozen=True)
class StudyAnalysis:
    analysis: Analysis
    trials_used: int
    notes: list[str]


class NoAnalysableData(ValueError):
    """Nothing to analyse yet (no finished main trials)."""


def analysis_frame(session: Session, context: ExportContext, *, dvs: list[str]) -> tuple[pd.DataFrame, list[str]]:
    """trials.csv as a frame; trials not done become missing cells, said in the notes."""
    frame = pd.DataFrame(list(trial_rows(session, context)))
    if frame.empty:
        raise NoAnalysableData(f"study {context.study_slug!r} has no trials yet")
    return frame, mask_unfinished(frame, dvs)


def mask_unfinished(frame: pd.DataFrame, dvs: list[str]) -> list[str]:
    """Make the DVs of trials not done missing cells, in place; the note that says so."""
    # Only finished trials measure a condition; an abandoned trial's partial metrics do not.
    unfinished = frame["status"] != "done"
    for dv in dvs:
        if dv in frame.columns:
            frame[dv] = frame[dv].mask(unfinished)
    return [f"Trials not done (yet) count as missing: {int(unfinished.sum())}."] if unfinished.any() else []


def study_analysis(
    session: Session,
    study: Study,
    *,
    dvs: list[str],
    within: list[str],
    between: list[str] | None = None,
    drop_incomplete: bool = True,
    include_excluded: bool = False,
) -> StudyAnalysis:
    """The repeated-measures (with `between`: mixed-design) analysis of a study's trials
    (raises AnalysisInputError)."""
    context = export_context(session, study)
    frame, notes = analysis_frame(session, context, dvs=dvs)
    spec = AnalysisSpec(
        dvs=dvs,
        within=within,
        between=between or [],
        drop_incomplete=drop_incomplete,
        include_excluded=include_excluded,
    )
    analysis = run(frame, spec)
    # The filters belong in every DV's notes: the dashboard and report show those.
    results = {
        dv: result.model_copy(update={"notes": [*notes, *result.notes]}) for dv, result in analysis.results.items()
    }
    analysis = Analysis(spec=analysis.spec, results=results, cells=analysis.cells)
    return StudyAnalysis(analysis=analysis, trials_used=len(frame), notes=notes)
