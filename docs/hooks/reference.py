"""MkDocs hook: the reference pages, generated from the code at every build.

- `reference/cli.md`: every `steakhouse` command's `--help`, walked from the real parser;
- `reference/study-config.md`: the study config's fields, from the pydantic schema;
- `reference/codebook.md`: the export files' columns, from the column specs (store/codebook.py);
- `reference/http-api.md`: every HTTP route, from the app's OpenAPI document;
- `results/index.md`: the list of results pages (each written by `bench/record.py`).

Generated at build time, never committed, so a reference page cannot go stale; `mkdocs build
--strict` (run by `make docs` and `make test`) fails when a page links to one that is missing.
"""

from __future__ import annotations

import argparse
import os
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files


def _cli_page() -> str:
    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width: fix it for a stable page
    from steakhouse.cli.main import build_parser

    parts = [
        "# Command line",
        "",
        "Every `steakhouse` command, as its `--help` prints it (generated from the parser).",
    ]

    def walk(parser: argparse.ArgumentParser, name: str, depth: int) -> None:
        parts.extend(["", f"{'#' * min(depth, 4)} `{name}`", "", "```text", parser.format_help().rstrip(), "```"])
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub_name, sub in action.choices.items():
                    walk(sub, f"{name} {sub_name}", depth + 1)

    walk(build_parser(), "steakhouse", 2)
    return "\n".join(parts) + "\n"


def _type_text(schema: dict[str, Any]) -> str:
    if "$ref" in schema:
        return f"[{schema['$ref'].rsplit('/', 1)[-1]}](#{schema['$ref'].rsplit('/', 1)[-1].lower()})"
    if "anyOf" in schema:
        return " or ".join(_type_text(s) for s in schema["anyOf"])
    if "enum" in schema:
        return " | ".join(f"`{v!r}`" for v in schema["enum"])
    if "const" in schema:
        return f"`{schema['const']!r}`"
    kind = schema.get("type", "any")
    if kind == "array":
        items = schema.get("items") or (schema.get("prefixItems") or [{}])[0]
        return f"list of {_type_text(items)}"
    if kind == "object" and "additionalProperties" in schema and isinstance(schema["additionalProperties"], dict):
        return f"table of {_type_text(schema['additionalProperties'])}"
    return str(kind)


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _field_comments(model: type) -> dict[str, str]:
    """The `# comment` lines right above each field in the model's source: the config's
    field documentation lives there (read here, so the page says what the code says)."""
    import inspect

    notes: dict[str, str] = {}
    pending: list[str] = []
    for line in inspect.getsource(model).splitlines()[1:]:
        text = line.strip()
        if text.startswith("#"):
            pending.append(text.lstrip("#").strip())
        elif text.split(":", 1)[0].isidentifier() and ":" in text and len(line) - len(line.lstrip()) == 4:
            if pending:
                notes[text.split(":", 1)[0]] = " ".join(pending)
            pending = []
        else:
            pending = []
    return notes


def _model_table(name: str, schema: dict[str, Any], notes: dict[str, str] | None = None) -> list[str]:
    lines = [f"## {name}", ""]
    if schema.get("description"):
        lines += [" ".join(schema["description"].split()), ""]
    required = set(schema.get("required", ()))
    lines += ["| Key | Type | Default | Description |", "|---|---|---|---|"]
    for key, prop in schema.get("properties", {}).items():
        default = "required" if key in required else f"`{prop['default']!r}`" if "default" in prop else ""
        about = " ".join(prop.get("description", "").split()) or (notes or {}).get(key, "")
        lines.append(f"| `{key}` | {_cell(_type_text(prop))} | {_cell(default)} | {_cell(about)} |")
    return [*lines, ""]


def _study_config_page() -> str:
    from steakhouse.study import config as study_config
    from steakhouse.study.config import StudyConfig

    schema = StudyConfig.model_json_schema()

    def notes(name: str) -> dict[str, str]:
        model = getattr(study_config, name, None)
        return _field_comments(model) if isinstance(model, type) else {}

    parts = [
        "# Study config",
        "",
        "A study is a TOML file in `studies/` (or uploaded from the dashboard); unknown keys are errors.",
        "`steakhouse study check FILE…` validates files. These tables are generated from the pydantic",
        "schema (`backend/steakhouse/study/config.py`), so they say exactly what is accepted.",
        "",
    ]
    parts += _model_table("StudyConfig (the top level)", schema, notes("StudyConfig"))
    for name, sub in sorted(schema.get("$defs", {}).items()):
        if sub.get("type") == "object" or "properties" in sub:
            parts += _model_table(name, sub, notes(name))
    return "\n".join(parts)


def _codebook_page() -> str:
    from steakhouse.store.codebook import codebook_markdown
    from steakhouse.store.export_columns import ExportContext

    context = ExportContext(study_slug="STUDY", study_id=0, active_since=datetime(2000, 1, 1, tzinfo=UTC))
    body = codebook_markdown(context).split("\n", 1)[1]
    intro = (
        "# Export codebook\n\n"
        "Every export (`steakhouse export --study S --out DIR`, or the dashboard's downloads) writes this\n"
        "codebook beside the CSV files, with the study's own questionnaire items and recruitment-id\n"
        "columns filled in; this page is the same text for a study with none.\n"
    )
    return intro + body


def _http_page() -> str:
    from steakhouse.server.main import create_app
    from steakhouse.server.settings import Settings

    spec = create_app(Settings()).openapi()
    parts = [
        "# HTTP API",
        "",
        "Generated from the app's OpenAPI document (served live at `/openapi.json`, browsable at `/docs`).",
        "Admin routes (`/api/admin/…`) need the researcher credential; participant routes the",
        "participant's bearer token. The websocket messages are on the [websocket page](../websocket.md).",
        "",
        "| Method | Path | Summary |",
        "|---|---|---|",
    ]
    for path, methods in sorted(spec["paths"].items()):
        for method, op in methods.items():
            doc = (op.get("description") or "").strip().split("\n\n")[0]
            summary = " ".join(doc.split()) or op.get("summary") or op.get("operationId", "")
            parts.append(f"| {method.upper()} | `{path}` | {_cell(summary)} |")
    return "\n".join(parts) + "\n"


def _results_index(docs_dir: Path) -> str:
    pages = sorted(p for p in (docs_dir / "results").glob("*.md") if p.name != "index.md")
    parts = [
        "# Results",
        "",
        "Every figure here was written by the command that measured it (`bench/record.py` runs the",
        "command and writes the page with the command, the date and the machine's load beside the",
        "output). To refresh a page, run the command at its top again.",
        "",
    ]
    for page in pages:
        title = page.read_text(encoding="utf-8").splitlines()[0].lstrip("# ").strip()
        parts.append(f"- [{title}]({page.name})")
    if not pages:
        parts.append("No results recorded yet.")
    return "\n".join(parts) + "\n"


def on_files(files: Files, config: MkDocsConfig) -> Files:
    docs_dir = Path(config["docs_dir"])
    generated = {
        "reference/cli.md": _cli_page(),
        "reference/study-config.md": _study_config_page(),
        "reference/codebook.md": _codebook_page(),
        "reference/http-api.md": _http_page(),
        "results/index.md": _results_index(docs_dir),
    }
    for uri, content in generated.items():
        existing = files.get_file_from_path(uri)
        if existing is not None:
            files.remove(existing)
        files.append(File.generated(config, uri, content=content))
    return files
