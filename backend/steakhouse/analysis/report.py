"""The analysis report: one document model, rendered as Markdown and as HTML, plus PNG plots.

The content is built once as a list of blocks (heading, paragraph, list, table, image) and
rendered twice, so the Markdown and HTML reports cannot drift apart. The CLI's plain-text output
is the Markdown rendering without images.
"""

from __future__ import annotations

import html
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from steakhouse.analysis.models import DvAnalysis
from steakhouse.analysis.pipeline import Analysis
from steakhouse.analysis.plot import ERROR_BAR_CAPTION, interaction_png


@dataclass(frozen=True)
class Heading:
    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    text: str


@dataclass(frozen=True)
class Bullets:
    items: list[str]


@dataclass(frozen=True)
class Table:
    header: list[str]
    rows: list[list[str]]


@dataclass(frozen=True)
class Image:
    path: str
    alt: str
    caption: str


Block = Heading | Paragraph | Bullets | Table | Image


@dataclass(frozen=True)
class ReportFiles:
    markdown: Path
    html: Path
    images: dict[str, Path]


def fmt(value: float | None, digits: int = 3) -> str:
    """Fixed decimals for ordinary sizes, scientific for tiny ones, an em dash when undefined."""
    if value is None:
        return "—"
    if float(value).is_integer() and abs(value) < 1e6:
        return str(int(value))
    if value != 0 and abs(value) < 10 ** (-digits):
        return f"{value:.2e}"
    return f"{value:.{digits}f}"


def fmt_p(value: float | None) -> str:
    if value is None:
        return "—"
    return "< 1e-16" if value < 1e-16 else f"{value:.4g}"


def image_name(dv: str, taken: set[str]) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", dv).strip("._") or "dv"
    name, n = f"{stem}_interaction.png", 2
    while name in taken:
        name, n = f"{stem}_{n}_interaction.png", n + 1
    taken.add(name)
    return name


def dv_blocks(result: DvAnalysis, image: str | None) -> list[Block]:
    design = " × ".join(
        f"{factor} ({len(levels)} levels: {', '.join(levels)})" for factor, levels in result.levels.items()
    )
    if result.between:
        strata = f"{' × '.join(result.within)} within subject, {' × '.join(result.between)} between subjects"
        title = "Mixed-design ANOVA"
    else:
        strata, title = "all within subject", "Repeated-measures ANOVA"
    blocks: list[Block] = [
        Heading(2, result.dv),
        Paragraph(f"Design: {design}, {strata}. n = {result.n_subjects} subjects."),
        Bullets(result.notes),
        Heading(3, title),
        Table(
            ["Effect", "df1", "df2", "F", "p", "ε (GG)", "p (GG)", "ηp²", "ηG²"],
            [
                [
                    name.replace(":", " × "),
                    fmt(e.df1),
                    fmt(e.df2),
                    fmt(e.F),
                    fmt_p(e.p),
                    fmt(e.eps_gg),
                    fmt_p(e.p_gg),
                    fmt(e.np2),
                    fmt(e.ng2),
                ]
                for name, e in result.effects.items()
            ],
        ),
    ]
    if result.simple_effects:
        first = result.simple_effects[0]
        others = [f for f in result.within if f not in (first.factor, first.by)]
        averaged = f" (averaged over {', '.join(others)})" if others else ""
        blocks += [
            Heading(3, f"Simple main effects of {first.factor} within {first.by}"),
            Paragraph(
                f"Paired t-tests on subject means{averaged}; Holm correction over the "
                f"{len(result.simple_effects)} tests."
            ),
            Table(
                [first.by, "Comparison", "Mean diff", "t", "df", "p", "p (Holm)", "d_z"],
                [
                    [
                        s.by_level,
                        f"{s.levels[0]} − {s.levels[1]}",
                        fmt(s.mean_diff),
                        fmt(s.t),
                        str(s.df),
                        fmt_p(s.p),
                        fmt_p(s.p_holm),
                        fmt(s.cohen_dz),
                    ]
                    for s in result.simple_effects
                ],
            ),
        ]
    blocks += [
        Heading(3, "Cell means"),
        Table(
            [*result.within, *result.between, "n", "Mean", "SD"],
            [[*c.levels.values(), str(c.n), fmt(c.mean), fmt(c.sd)] for c in result.descriptives],
        ),
    ]
    if image is not None:
        blocks.append(Image(image, f"Interaction plot of {result.dv}", ERROR_BAR_CAPTION))
    return blocks


def document(
    analysis: Analysis, source: str, images: dict[str, str] | None = None, preface: Sequence[Block] = ()
) -> list[Block]:
    """`preface`: blocks that come first (a pilot's quality statement)."""
    spec = analysis.spec
    options = [
        f"Source: {source}",
        f"Subject column: {spec.subject}",
        f"Within factors: {' × '.join(spec.within)}",
        *([f"Between factors: {' × '.join(spec.between)}"] if spec.between else []),
        "Practice rows: " + ("kept" if spec.include_practice else "excluded"),
        "Excluded participants: " + ("kept" if spec.include_excluded else "left out"),
        "Incomplete subjects: " + ("dropped" if spec.drop_incomplete else "refused"),
        "Sphericity: Greenhouse–Geisser epsilon and corrected p reported for every effect.",
    ]
    blocks: list[Block] = [*preface, Heading(1, "Repeated-measures ANOVA report"), Bullets(options)]
    for dv, result in analysis.results.items():
        blocks += dv_blocks(result, (images or {}).get(dv))
    return blocks


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for block in blocks:
        match block:
            case Heading(level, text):
                out.append(f"{'#' * level} {text}")
            case Paragraph(text):
                out.append(text)
            case Bullets(items):
                out.append("\n".join(f"- {item}" for item in items))
            case Table(header, rows):
                lines = [
                    "| " + " | ".join(_md_cell(h) for h in header) + " |",
                    "|" + "|".join("---" for _ in header) + "|",
                    *("| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows),
                ]
                out.append("\n".join(lines))
            case Image(path, alt, caption):
                out.append(f"![{alt}]({path})\n\n*{caption}*")
    return "\n\n".join(out) + "\n"


# Public: the server allows exactly this inline style in its CSP (server/security_headers.py).
REPORT_CSS = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.6rem; text-align: right; }
th:first-child, td:first-child { text-align: left; }
figure img { max-width: 100%; }
"""


def render_html(blocks: list[Block], title: str) -> str:
    e = html.escape
    body: list[str] = []
    for block in blocks:
        match block:
            case Heading(level, text):
                body.append(f"<h{level}>{e(text)}</h{level}>")
            case Paragraph(text):
                body.append(f"<p>{e(text)}</p>")
            case Bullets(items):
                body.append("<ul>" + "".join(f"<li>{e(i)}</li>" for i in items) + "</ul>")
            case Table(header, rows):
                head = "".join(f"<th>{e(h)}</th>" for h in header)
                cells = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in rows)
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{cells}</tbody></table>")
            case Image(path, alt, caption):
                body.append(
                    f'<figure><img src="{e(path)}" alt="{e(alt)}"><figcaption>{e(caption)}</figcaption></figure>'
                )
    return (
        f'<!doctype html>\n<html lang="en"><head><meta charset="utf-8"><title>{e(title)}</title>'
        f"<style>{REPORT_CSS}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


def write_report(analysis: Analysis, out_dir: Path, source: str, preface: Sequence[Block] = ()) -> ReportFiles:
    """report.md, report.html and one interaction PNG per DV, into `out_dir`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    taken: set[str] = set()
    names = {dv: image_name(dv, taken) for dv in analysis.results}
    images: dict[str, Path] = {}
    for dv, name in names.items():
        path = out_dir / name
        path.write_bytes(interaction_png(analysis.cells[dv]))
        images[dv] = path
    blocks = document(analysis, source, names, preface)
    markdown = out_dir / "report.md"
    markdown.write_text(render_markdown(blocks), encoding="utf-8")
    page = out_dir / "report.html"
    page.write_text(render_html(blocks, f"ANOVA report: {source}"), encoding="utf-8")
    return ReportFiles(markdown=markdown, html=page, images=images)
