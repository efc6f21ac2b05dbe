"""From raw trial rows to one complete subject × cell table per dependent variable.

The ANOVA needs exactly one number per subject and design cell. This module gets there and says
how: practice rows are dropped (unless asked otherwise), repeated rows of a subject in one cell are
averaged, and a cell is missing when it has no row *or* any of its rows has no value (NaN is a
missing observation; averaging the remaining rows would silently weight the cell towards the
trials that happened to succeed). Subjects with a missing cell are refused, naming them, or
dropped when the caller asked for that.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from steakhouse.analysis.models import AnalysisSpec, DroppedSubject, MissingCell

_TRUE_WORDS = frozenset({"true", "t", "yes", "y"})
_FALSE_WORDS = frozenset({"false", "f", "no", "n"})
_TRUE = _TRUE_WORDS | {"1", "1.0"}
_FALSE = _FALSE_WORDS | {"0", "0.0"}
# What a CSV cell without a value looks like once read as text.
_BLANK = frozenset({"", "nan", "na", "n/a", "null", "none", "<na>"})


class AnalysisInputError(ValueError):
    """The data cannot be analysed as asked (missing column, bad value, too few subjects)."""


class IncompleteSubjectsError(AnalysisInputError):
    """Some subjects lack at least one design cell for a dependent variable."""

    def __init__(self, dv: str, within: list[str], incomplete: list[DroppedSubject], n_total: int):
        self.dv = dv
        self.incomplete = incomplete
        self.n_total = n_total
        design = " × ".join(within)
        named = "; ".join(_describe(s) for s in incomplete)
        n_complete = n_total - len(incomplete)
        advice = (
            f"Rerun with --drop-incomplete to analyse the {n_complete} complete subjects."
            if n_complete >= 2
            else f"Only {n_complete} subject(s) have every cell: check the factor columns."
        )
        super().__init__(
            f"{dv}: {len(incomplete)} of {n_total} subjects miss at least one {design} cell: {named}. {advice}"
        )


def _describe(subject: DroppedSubject, limit: int = 3) -> str:
    cells = [
        ", ".join(f"{k}={v}" for k, v in cell.levels.items()) + f" ({cell.reason})"
        for cell in subject.missing_cells[:limit]
    ]
    more = len(subject.missing_cells) - limit
    if more > 0:
        cells.append(f"+{more} more")
    return f"{subject.subject} [{'; '.join(cells)}]"


@dataclass(frozen=True)
class CellMeans:
    """One DV as a complete subjects × cells matrix, plus how it was made.

    `wide` has one row per subject (index, sorted) and one column per cell; columns are a
    MultiIndex over `factors` in `itertools.product` order of `levels`, so the first factor
    varies slowest. That order is what the Kronecker contrasts of `rm_anova` assume.
    """

    dv: str
    factors: tuple[str, ...]
    levels: dict[str, list[str]]
    wide: pd.DataFrame
    rows_used: int
    max_rows_per_cell: int
    nan_rows: int
    dropped: list[DroppedSubject]
    # Between-subject factors (a mixed design): each subject's level of each, one row per
    # subject of `wide` (same index), and their levels. Empty for a fully within design.
    between: tuple[str, ...] = ()
    between_levels: dict[str, list[str]] = field(default_factory=dict)
    groups: pd.DataFrame = field(default_factory=pd.DataFrame)

    @property
    def n_subjects(self) -> int:
        return int(self.wide.shape[0])

    @property
    def averaged(self) -> bool:
        return self.max_rows_per_cell > 1

    def long(self) -> pd.DataFrame:
        """One row per subject × cell: subject, factor columns, DV."""
        stacked = self.wide.stack(list(range(len(self.factors))), future_stack=True)
        frame = stacked.rename(self.dv).reset_index()
        return frame.rename(columns={frame.columns[0]: "subject"})


def natural_levels(values: pd.Series) -> list[str]:
    """Distinct levels, numerically ordered when they all read as numbers (so 4 < 10)."""
    distinct = [str(v) for v in pd.unique(values)]
    try:
        return sorted(distinct, key=float)
    except ValueError:
        return sorted(distinct)


def _parse_bool_column(column: pd.Series, name: str) -> pd.Series:
    if column.dtype == bool:
        return column
    text = column.astype(str).str.strip().str.lower()
    bad = sorted(set(text[~text.isin(_TRUE | _FALSE)]))
    if bad:
        raise AnalysisInputError(f"column {name!r} must hold true/false values; found {', '.join(map(repr, bad[:5]))}")
    return text.isin(_TRUE)


def _parse_numeric_column(column: pd.Series, name: str) -> pd.Series:
    """Numbers stay numbers, true/false become 1/0 (a proportion), empty/NaN stays NaN."""
    if pd.api.types.is_bool_dtype(column) or pd.api.types.is_numeric_dtype(column):
        return column.astype(float)
    text = column.astype(str).str.strip()
    lowered = text.str.lower()
    numbers = pd.to_numeric(text, errors="coerce").astype(float)
    numbers = numbers.mask(lowered.isin(_TRUE_WORDS), 1.0).mask(lowered.isin(_FALSE_WORDS), 0.0)
    blank = text.isna() | lowered.isin(_BLANK)  # pandas' own NA survives astype(str)
    unparsed = numbers.isna() & ~blank.fillna(True).astype(bool)
    if unparsed.any():
        examples = ", ".join(repr(v) for v in text[unparsed].unique()[:5])
        raise AnalysisInputError(f"column {name!r} must be numeric; found {examples}")
    return numbers


def normalise(frame: pd.DataFrame, spec: AnalysisSpec) -> tuple[pd.DataFrame, list[str]]:
    """Check the columns, drop practice rows, and type subject/factors as text, DVs as float."""
    needed = [spec.subject, *spec.within, *spec.between, *spec.dvs]
    missing = [c for c in dict.fromkeys(needed) if c not in frame.columns]
    if missing:
        raise AnalysisInputError(
            f"column(s) {', '.join(map(repr, missing))} not in the data; "
            f"available: {', '.join(map(str, frame.columns))}"
        )
    overlap = set(spec.dvs) & {spec.subject, *spec.within, *spec.between}
    if overlap:
        raise AnalysisInputError(f"{sorted(overlap)} cannot be both a DV and a factor/subject")

    notes: list[str] = []
    data = frame
    if spec.practice_column in data.columns:
        is_practice = _parse_bool_column(data[spec.practice_column], spec.practice_column)
        n_practice = int(is_practice.sum())
        if spec.include_practice:
            notes.append(f"Practice rows kept on request ({n_practice} rows).")
        else:
            data = data[~is_practice.to_numpy()]
            notes.append(f"Practice rows excluded: {n_practice} of {len(frame)} rows.")
    else:
        notes.append(f"No {spec.practice_column!r} column; every row counts as a main trial.")
    if spec.excluded_column in data.columns:
        is_excluded = _parse_bool_column(data[spec.excluded_column], spec.excluded_column)
        n_excluded = int(is_excluded.sum())
        if spec.include_excluded:
            notes.append(f"Rows of excluded participants kept on request ({n_excluded} rows).")
        elif n_excluded:
            data = data[~is_excluded.to_numpy()]
            notes.append(f"Rows of excluded participants left out: {n_excluded}.")
    if data.empty:
        raise AnalysisInputError("no rows left to analyse after excluding practice rows")

    typed = pd.DataFrame(index=data.index)
    for column in (spec.subject, *spec.within, *spec.between):
        values = data[column]
        if values.isna().any():
            first = int(np.flatnonzero(values.isna().to_numpy())[0])
            raise AnalysisInputError(
                f"column {column!r} has an empty value (data row {first + 1}); every row needs a "
                "subject and a level of each factor"
            )
        typed[column] = values.map(_level_text)
    for dv in spec.dvs:
        typed[dv] = _parse_numeric_column(data[dv], dv)
    return typed.reset_index(drop=True), notes


def _level_text(value: object) -> str:
    # 4.0 read from a float column is the level "4", as it is in a text column.
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return str(int(value))
    return str(value)


def cell_means(data: pd.DataFrame, dv: str, spec: AnalysisSpec) -> CellMeans:
    """Average a normalised frame to subject × cell means and enforce completeness for `dv`."""
    within = list(spec.within)
    levels = {factor: natural_levels(data[factor]) for factor in within}
    for factor, found in levels.items():
        if len(found) < 2:
            raise AnalysisInputError(
                f"within factor {factor!r} has only the level {found!r} in the analysed rows; it needs at least two"
            )
    keys = [spec.subject, *within]
    grouped = data.groupby(keys, sort=False)[dv]
    summary = pd.DataFrame({"rows": grouped.size(), "valid": grouped.count(), "mean": grouped.mean()})
    # Strict: one NaN row makes the whole cell missing (see the module docstring).
    summary.loc[summary["valid"] < summary["rows"], "mean"] = np.nan

    subjects = natural_levels(data[spec.subject])
    cells = list(itertools.product(*(levels[f] for f in within)))
    columns = pd.MultiIndex.from_tuples(cells, names=within)
    means = summary["mean"].unstack(within)
    if not isinstance(means.columns, pd.MultiIndex):  # one factor: keep the cell-tuple shape
        means.columns = pd.MultiIndex.from_arrays([means.columns], names=within)
    means = means.reindex(index=subjects, columns=columns)
    nan_cells = set(summary.index[summary["valid"] < summary["rows"]])

    incomplete: list[DroppedSubject] = []
    for subject in subjects:
        row = means.loc[subject]
        holes = [cell for cell in cells if pd.isna(row[cell])]
        if holes:
            incomplete.append(
                DroppedSubject(
                    subject=subject,
                    missing_cells=[
                        MissingCell(
                            levels=dict(zip(within, cell, strict=True)),
                            reason="NaN" if (subject, *cell) in nan_cells else "no row",
                        )
                        for cell in holes
                    ],
                )
            )
    if incomplete and not spec.drop_incomplete:
        raise IncompleteSubjectsError(dv, within, incomplete, len(subjects))

    complete = [s for s in subjects if s not in {d.subject for d in incomplete}]
    if len(complete) < 2:
        raise AnalysisInputError(
            f"{dv}: only {len(complete)} of {len(subjects)} subjects have every "
            f"{' × '.join(within)} cell; a repeated-measures ANOVA needs at least two"
        )
    used = summary.loc[[k for k in summary.index if k[0] in set(complete)]]
    wide = means.loc[complete]
    wide.index.name = spec.subject
    between, between_levels, groups = _between_groups(data, spec, complete, dv)
    return CellMeans(
        dv=dv,
        factors=tuple(within),
        levels=levels,
        wide=wide,
        rows_used=int(used["rows"].sum()),
        max_rows_per_cell=int(used["rows"].max()),
        nan_rows=int((summary["rows"] - summary["valid"]).sum()),
        dropped=incomplete,
        between=between,
        between_levels=between_levels,
        groups=groups,
    )


def _between_groups(
    data: pd.DataFrame, spec: AnalysisSpec, subjects: list[str], dv: str
) -> tuple[tuple[str, ...], dict[str, list[str]], pd.DataFrame]:
    """Each subject's one level of every between factor (refused when a subject has two)."""
    between = tuple(spec.between)
    if not between:
        return (), {}, pd.DataFrame(index=pd.Index(subjects, name=spec.subject))
    rows = data[data[spec.subject].isin(set(subjects))]
    per_subject = rows.groupby(spec.subject)[list(between)].nunique()
    for factor in between:
        mixed = per_subject.index[per_subject[factor] > 1].tolist()
        if mixed:
            raise AnalysisInputError(
                f"{factor!r} is not a between-subject factor: subject(s) {', '.join(map(str, mixed[:5]))} "
                f"have rows at several of its levels (a within factor goes in `within`)"
            )
    groups = rows.groupby(spec.subject)[list(between)].first().reindex(subjects)
    levels = {factor: natural_levels(groups[factor]) for factor in between}
    for factor, found in levels.items():
        if len(found) < 2:
            raise AnalysisInputError(
                f"{dv}: between factor {factor!r} has only the level {found!r} among the analysed subjects; "
                "it needs at least two"
            )
    return between, levels, groups


def preparation_notes(cells: CellMeans) -> list[str]:
    """Plain-language account of what `cell_means` did, for the JSON and the report."""
    n_cells = cells.wide.shape[1]
    notes = []
    if cells.averaged:
        notes.append(
            f"Repeated rows averaged: {cells.rows_used} rows became "
            f"{cells.n_subjects * n_cells} subject × cell means "
            f"(up to {cells.max_rows_per_cell} rows per subject and cell)."
        )
    else:
        notes.append("One row per subject and cell; nothing was averaged.")
    if cells.nan_rows:
        notes.append(
            f"{cells.nan_rows} row(s) had no value for {cells.dv} (NaN); each made its "
            "subject × cell missing rather than being averaged away."
        )
    if cells.dropped:
        names = ", ".join(d.subject for d in cells.dropped)
        notes.append(
            f"Dropped {len(cells.dropped)} incomplete subject(s) (--drop-incomplete): {names}. "
            f"n used = {cells.n_subjects}."
        )
    return notes
