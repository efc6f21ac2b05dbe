"""One call from a trials table to the full analysis of each dependent variable."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from steakhouse.analysis.descriptives import cell_stats
from steakhouse.analysis.mixed_anova import mixed_anova
from steakhouse.analysis.models import AnalysisSpec, DvAnalysis
from steakhouse.analysis.prepare import (
    AnalysisInputError,
    CellMeans,
    IncompleteSubjectsError,
    cell_means,
    normalise,
    preparation_notes,
)
from steakhouse.analysis.rm_anova import rm_anova
from steakhouse.analysis.simple_effects import simple_effects


class IncompleteDataError(AnalysisInputError):
    """Incomplete subjects for one or more DVs; the message covers every DV at once."""

    def __init__(self, errors: list[IncompleteSubjectsError]):
        self.errors = errors
        super().__init__("\n".join(str(e) for e in errors))


def prepare_all(frame: pd.DataFrame, spec: AnalysisSpec) -> tuple[dict[str, CellMeans], list[str]]:
    """Cell means for every DV, refusing (all DVs reported together) if any is incomplete."""
    data, notes = normalise(frame, spec)
    spec, left_out = without_constant_factors(data, spec)
    notes = [*notes, *left_out]
    prepared: dict[str, CellMeans] = {}
    refused: list[IncompleteSubjectsError] = []
    for dv in spec.dvs:
        try:
            prepared[dv] = cell_means(data, dv, spec)
        except IncompleteSubjectsError as exc:
            refused.append(exc)
    if refused:
        raise IncompleteDataError(refused)
    return prepared, notes


def without_constant_factors(data: pd.DataFrame, spec: AnalysisSpec) -> tuple[AnalysisSpec, list[str]]:
    """A within factor with one level in the analysed rows (a study that fixes the planner, say)
    has no effect to test: it is left out, and a note says so, as long as another factor varies.
    With none varying the spec stays as it is, and cell_means refuses with the reason."""
    constant = [f for f in spec.within if data[f].nunique() < 2]
    if not constant or len(constant) == len(spec.within):
        return spec, []
    notes = [
        f"Within factor {f!r} has one level ({data[f].iloc[0]!r}) in the analysed rows: left out of the model."
        for f in constant
    ]
    return spec.model_copy(update={"within": [f for f in spec.within if f not in constant]}), notes


def analyse_cells(cells: CellMeans, notes: list[str]) -> DvAnalysis:
    effects = mixed_anova(cells) if cells.between else rm_anova(cells)
    undefined = [name for name, effect in effects.items() if effect.F is None]
    if undefined:
        notes = [
            *notes,
            f"No within-subject error variance for {', '.join(undefined)}: F and p undefined.",
        ]
    if cells.between:
        sizes = cells.groups.loc[cells.wide.index].value_counts().sort_index()
        groups = ", ".join(f"{'/'.join(map(str, k if isinstance(k, tuple) else (k,)))}: {n}" for k, n in sizes.items())
        notes = [
            *notes,
            f"Between subjects: {' × '.join(cells.between)} (subjects per group: {groups}); mixed-design ANOVA, "
            "type III (unweighted means). Simple effects and the interaction plot pool the groups.",
        ]
    return DvAnalysis(
        dv=cells.dv,
        within=list(cells.factors),
        between=list(cells.between),
        levels={**cells.levels, **cells.between_levels},
        n_subjects=cells.n_subjects,
        rows_used=cells.rows_used,
        max_rows_per_cell=cells.max_rows_per_cell,
        averaged=cells.averaged,
        dropped_subjects=cells.dropped,
        effects=effects,
        simple_effects=simple_effects(cells),
        descriptives=cell_stats(cells),
        notes=[*notes, *preparation_notes(cells)],
    )


@dataclass(frozen=True)
class Analysis:
    """Results per DV, and the cell means they came from (the plots need the subject level)."""

    spec: AnalysisSpec
    results: dict[str, DvAnalysis]
    cells: dict[str, CellMeans]

    def to_json_dict(self) -> dict[str, dict]:
        """The docs/architecture.md JSON: {dv: {n_subjects, effects, simple_effects, ...}}."""
        return {dv: result.model_dump(mode="json") for dv, result in self.results.items()}


def run(frame: pd.DataFrame, spec: AnalysisSpec) -> Analysis:
    prepared, notes = prepare_all(frame, spec)
    results = {dv: analyse_cells(cells, notes) for dv, cells in prepared.items()}
    factors = next(iter(prepared.values())).factors if prepared else tuple(spec.within)
    return Analysis(spec=spec.model_copy(update={"within": list(factors)}), results=results, cells=prepared)


def analyze(frame: pd.DataFrame, spec: AnalysisSpec) -> dict[str, DvAnalysis]:
    """The analysis as models: {dv: DvAnalysis}, in the order of `spec.dvs`."""
    return run(frame, spec).results
