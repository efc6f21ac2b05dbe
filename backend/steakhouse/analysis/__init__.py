"""Repeated-measures ANOVA, simple effects, descriptives and reports for study exports.

Entry point: `run(frame, AnalysisSpec(...))` → `Analysis` (results per DV plus the cell means);
`analyze` returns just the results. `report.write_report` renders Markdown, HTML and PNGs.
"""

from steakhouse.analysis.models import AnalysisSpec, DvAnalysis, EffectResult, SimpleEffect
from steakhouse.analysis.pipeline import Analysis, IncompleteDataError, analyze, run
from steakhouse.analysis.prepare import AnalysisInputError, IncompleteSubjectsError

__all__ = [
    "Analysis",
    "AnalysisInputError",
    "AnalysisSpec",
    "DvAnalysis",
    "EffectResult",
    "IncompleteDataError",
    "IncompleteSubjectsError",
    "SimpleEffect",
    "analyze",
    "run",
]
