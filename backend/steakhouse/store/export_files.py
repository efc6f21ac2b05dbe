"""An export written to a folder: the four CSV files and codebook.md. Here rather than in
export.py because the codebook is generated from export.py's tables (one direction of import)."""

from __future__ import annotations

from pathlib import Path

from sqlalchemy.orm import Session

from steakhouse.store.codebook import codebook_markdown
from steakhouse.store.export import TABLES, write_table
from steakhouse.store.export_columns import ExportContext


def write_export(session: Session, context: ExportContext, out_dir: Path) -> dict[str, int]:
    """All four CSV files and codebook.md into `out_dir`; returns rows per file."""
    out_dir.mkdir(parents=True, exist_ok=True)
    counts = {
        table.filename: write_table(session, context, table, out_dir / table.filename) for table in TABLES.values()
    }
    (out_dir / "codebook.md").write_text(codebook_markdown(context, counts), encoding="utf-8")
    return counts
