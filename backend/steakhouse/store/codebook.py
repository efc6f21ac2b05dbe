"""codebook.md: every column of every export file, generated from the column specs."""

from __future__ import annotations

from collections.abc import Mapping

from steakhouse.store.export import FORMULA_STARTS, TABLES
from steakhouse.store.export_columns import Column, ExportContext

_KIND_TEXT = {
    "text": "text",
    "integer": "integer",
    "number": "number",
    "boolean": "true/false",
    "datetime": "timestamp",
    "json": "JSON",
}

_CONVENTIONS = """\
## Conventions

- Files are UTF-8, comma-separated, with one header row; fields holding commas, quotes or line
  breaks are quoted (RFC 4180). Column order is stable across exports and versions (new columns
  are appended).
- Long (tidy) format: one row per unit named under each file. `participant_id` and `trial_id`
  join the files.
- An empty cell is a missing value (not applicable, not yet measured, not answered). Numbers use
  `.` as the decimal point; `true`/`false` are booleans; timestamps are ISO 8601 in UTC
  (`2025-01-31T12:00:00.123456Z`); JSON columns hold compact JSON.
- Spreadsheet safety: a text cell that starts with {starts} (also behind leading
  spaces, a byte-order mark or zero-width characters, or as a fullwidth or small form such as
  `＝`, or a minus sign `−`) is written with a leading apostrophe (`'`), so Excel, LibreOffice
  and Google Sheets show it as text instead of running it as a formula. Numeric columns are
  never altered (negative numbers keep their sign). To
  recover such a text value exactly, drop one leading apostrophe.
- Trial metrics in trials.csv are recomputable from events.csv alone with
  `steakhouse.server.game.metrics.trial_metrics` (the function the game loop uses).
- Analysis: `steakhouse analyze trials.csv --dv kb_gap_mean --dv interruptions --within planner
  layout`. It leaves out practice rows and rows with `participant_excluded` = true by default,
  and refuses participants without a value in every planner × layout cell (`--drop-incomplete`
  drops and lists them).
"""


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _column_table(columns: list[Column]) -> str:
    lines = ["| Column | Type | Unit | Description |", "|---|---|---|---|"]
    lines += [f"| `{c.name}` | {_KIND_TEXT[c.kind]} | {_cell(c.unit)} | {_cell(c.description)} |" for c in columns]
    return "\n".join(lines)


def _items_table(context: ExportContext) -> str:
    if not context.items:
        return "The study config asks no questionnaire items."
    lines = ["| Item | Prompt | Scale |", "|---|---|---|"]
    lines += [f"| `{i.id}` | {_cell(i.prompt)} | {_cell(i.scale)} |" for i in context.items]
    return "\n".join(lines)


def codebook_markdown(context: ExportContext, counts: Mapping[str, int] | None = None) -> str:
    spoken = {"\t": "a tab", "\r": "a carriage return"}
    starts = ", ".join(spoken.get(s, f"`{s}`") for s in FORMULA_STARTS)
    parts = [
        f"# Codebook: study `{context.study_slug}`",
        _CONVENTIONS.format(starts=starts).rstrip(),
    ]
    for table in TABLES.values():
        count = f" ({counts[table.filename]} rows)" if counts and table.filename in counts else ""
        parts.append(f"## {table.filename}{count}\n\nOne row per {table.row_unit}.")
        parts.append(_column_table(table.columns(context)))
    parts.append("## Questionnaire items\n\n" + _items_table(context))
    return "\n\n".join(parts) + "\n"
