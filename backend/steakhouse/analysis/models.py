"""Pydantic shapes of an analysis: what is asked (spec) and what comes back (results).

These are the edge of the analysis layer: the CLI prints them as JSON and the admin API returns
them, so their field names are the contract of docs/architecture.md (`n_subjects`, `effects` keyed by
`A`, `B`, `A:B`, each with `df1`, `df2`, `F`, `p`, `p_gg`, `eps_gg`, `np2`). Statistics that are
undefined (no within-subject variance, an infinite F) are `None`, never NaN, so the JSON is valid.
"""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


def finite(value: float) -> float | None:
    """A statistic as JSON can carry it: a float, or None when it is NaN or infinite."""
    as_float = float(value)
    return as_float if math.isfinite(as_float) else None


class AnalysisSpec(BaseModel):
    """What to analyse: dependent variables, within-subject factors and the row filters."""

    model_config = ConfigDict(frozen=True)

    dvs: list[str] = Field(min_length=1, description="dependent-variable columns")
    within: list[str] = Field(min_length=1, description="within-subject factor columns, in order")
    between: list[str] = Field(
        default_factory=list, description="between-subject factor columns (a mixed design), in order"
    )
    subject: str = "participant_id"
    include_practice: bool = False
    drop_incomplete: bool = False
    practice_column: str = "practice"
    # trials.csv flags participants a researcher excluded; their rows are left out by default.
    include_excluded: bool = False
    excluded_column: str = "participant_excluded"

    @field_validator("within", "between")
    @classmethod
    def _distinct_factors(cls, factors: list[str]) -> list[str]:
        if len(set(factors)) != len(factors):
            raise ValueError(f"factors must be distinct, got {factors}")
        return factors

    @model_validator(mode="after")
    def _within_or_between(self) -> AnalysisSpec:
        both = set(self.within) & set(self.between)
        if both:
            raise ValueError(f"{sorted(both)} cannot be both a within and a between factor")
        return self


class EffectResult(BaseModel):
    """One row of the repeated-measures ANOVA table."""

    df1: float
    df2: float
    F: float | None
    p: float | None
    eps_gg: float | None = Field(description="Greenhouse-Geisser epsilon (1 for 2-level effects)")
    p_gg: float | None = Field(description="p with both dfs multiplied by eps_gg")
    np2: float | None = Field(description="partial eta squared, SS / (SS + SS_error)")
    ng2: float | None = Field(description="generalised eta squared (all factors manipulated)")
    SS: float
    SS_error: float


class SimpleEffect(BaseModel):
    """A paired t-test between two levels of the first factor within one level of the second."""

    factor: str
    levels: tuple[str, str]
    by: str
    by_level: str
    n: int
    mean_diff: float = Field(description="mean of levels[0] minus mean of levels[1]")
    t: float | None
    df: int
    p: float | None
    p_holm: float | None = Field(description="Holm-corrected over all tests of this DV")
    p_bonferroni: float | None
    cohen_dz: float | None = Field(description="mean difference / sd of the differences")


class CellStats(BaseModel):
    """Descriptives of one design cell, over the subjects' cell means."""

    levels: dict[str, str]
    n: int
    mean: float | None
    sd: float | None


class MissingCell(BaseModel):
    levels: dict[str, str]
    reason: str = Field(description="'no row' or 'NaN' (a row whose value is missing)")


class DroppedSubject(BaseModel):
    subject: str
    missing_cells: list[MissingCell]


class DvAnalysis(BaseModel):
    """Everything reported for one dependent variable."""

    dv: str
    within: list[str]
    between: list[str] = Field(default_factory=list, description="between-subject factors (a mixed design)")
    levels: dict[str, list[str]] = Field(description="the levels of every factor, within and between")
    n_subjects: int
    rows_used: int
    max_rows_per_cell: int
    averaged: bool = Field(description="True when some subject had several rows in one cell")
    dropped_subjects: list[DroppedSubject]
    effects: dict[str, EffectResult]
    simple_effects: list[SimpleEffect]
    descriptives: list[CellStats]
    notes: list[str]
