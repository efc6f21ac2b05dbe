"""Tidy CSV exports of a study, streamed: trials, events, questionnaires, participants.

Every file is long format, UTF-8, one header row, columns in the stable order of
`export_columns`. Rows are produced by generators over the database (events one trial at a
time with `yield_per`, i.e. a server-side cursor on PostgreSQL) and written in chunks, so memory
stays bounded however many ticks a study logged.

Cells: empty = missing / not applicable; booleans `true`/`false`; timestamps ISO 8601 UTC
(`…Z`); JSON columns compact JSON. Text that a spreadsheet would run as a formula (starting with
`=`, `+`, `-`, `@`, tab or CR, also behind leading blanks, a BOM, or as a fullwidth sign) is
prefixed with an apostrophe — see `neutralise`.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import unicodedata
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from steakhouse.store import participants as participant_store
from steakhouse.store.export_columns import (
    EVENT_PAYLOAD_COLUMNS,
    EVENT_TAIL_COLUMNS,
    METRIC_COLUMNS,
    TLX_ITEMS,
    TLX_RAW,
    Column,
    ExportContext,
    event_columns,
    external_column,
    item_column,
    participant_columns,
    questionnaire_columns,
    trial_columns,
)
from steakhouse.store.models import Event, Participant, QuestionnaireAnswer, Trial

FORMULA_SIGNS = ("=", "+", "-", "@")
FORMULA_STARTS = (*FORMULA_SIGNS, "\t", "\r")
# What a spreadsheet skips before it looks for a formula sign: blanks (any Unicode space), a
# byte-order mark, zero-width characters.
_SKIPPED_LEAD = re.compile(r"^[\s\ufeff\u200b-\u200d\u2060]+")
# U+2212 MINUS SIGN is not folded to "-" by NFKC, but some spreadsheets read it as one.
_MINUS_SIGN = "\u2212"
CHUNK_ROWS = 500
EVENT_BATCH = 1000

Row = dict[str, Any]


def neutralise(text: str) -> str:
    """A text cell no spreadsheet will execute: a leading apostrophe before a formula start.

    Excel, LibreOffice and Google Sheets treat `=`, `+`, `-`, `@` (and a leading tab or CR
    before them) as the start of a formula, which can run commands or leak data (CSV
    injection, OWASP). The apostrophe makes them show the text as typed. Only text and JSON
    columns are neutralised; numbers keep their sign. The sign is looked for behind what a
    spreadsheet skips (` =1`, BOM + `=1`) and in its compatibility forms (fullwidth `＝`, `＋`,
    `－`, `＠`, the small forms, folded by NFKC), since imports normalise or trim those.
    """
    if text.startswith(FORMULA_STARTS):
        return "'" + text
    first = _SKIPPED_LEAD.sub("", text, count=1)[:1]
    if first and (first == _MINUS_SIGN or unicodedata.normalize("NFKC", first)[:1] in FORMULA_SIGNS):
        return "'" + text
    return text


def _iso(value: datetime) -> str:
    return value.astimezone(UTC).isoformat().replace("+00:00", "Z")


def format_cell(column: Column, value: Any) -> str:
    """One value as its CSV text, by the column's kind. Never raises: odd values become text."""
    if value is None:
        return ""
    kind = column.kind
    try:
        if kind == "boolean":
            return "true" if value else "false"
        if kind == "integer" and not isinstance(value, str):
            return str(int(value))
        if kind == "number" and not isinstance(value, str):
            if isinstance(value, int) and not isinstance(value, bool):
                return str(value)
            number = float(value)
            return repr(number) if math.isfinite(number) else ""
        if kind == "datetime" and isinstance(value, datetime):
            return _iso(value)
        if kind == "json":
            return neutralise(json.dumps(value, separators=(",", ":"), ensure_ascii=False, default=str))
    except (TypeError, ValueError, OverflowError):
        pass
    return neutralise(str(value))


def csv_chunks(columns: Sequence[Column], rows: Iterable[Mapping[str, Any]]) -> Iterator[str]:
    """The CSV text in chunks of CHUNK_ROWS rows (header first); never the whole file at once."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow([c.name for c in columns])
    for n, row in enumerate(rows, start=1):
        writer.writerow([format_cell(c, row.get(c.name)) for c in columns])
        if n % CHUNK_ROWS == 0:
            yield buffer.getvalue()
            buffer.seek(0)
            buffer.truncate()
    yield buffer.getvalue()


# -- rows -----------------------------------------------------------------------------------


def external_keys_of(session: Session, *, study_id: int) -> tuple[str, ...]:
    """Every recruitment id key any participant of the study gave, sorted (ext_* columns)."""
    keys: set[str] = set()
    for ids in session.scalars(select(Participant.external_ids).where(Participant.study_id == study_id)):
        keys.update((ids or {}).keys())
    return tuple(sorted(keys))


def _participant_fields(participant: Participant, context: ExportContext) -> Row:
    ids = participant.external_ids or {}
    return {
        "study": context.study_slug,
        "participant_id": participant.id,
        "external_key": participant.external_key,
        **{external_column(k): ids.get(k) for k in context.external_keys},
        "order_index": participant.order_index,
    }


def participant_rows(session: Session, context: ExportContext) -> Iterator[Row]:
    for p in participant_store.list_participants(session, study_id=context.study_id):
        yield {
            **_participant_fields(p, context),
            "study_version": p.study_version.version,
            "order_key": p.order_key,
            "status": participant_store.derived_status(p, active_since=context.active_since),
            "excluded": p.excluded_at is not None,
            "exclusion_reason": p.exclusion_reason,
            "created_at": p.created_at,
            "consented_at": p.consented_at,
            "completed_at": p.completed_at,
            "last_active_at": p.last_active_at,
            "trials_total": len(p.trials),
            "trials_done": sum(1 for t in p.trials if t.status in ("done", "abandoned")),
            "check_result": p.check_result,
            "check_reason": p.check_reason,
            "check_rtt_ms": p.check_rtt_ms,
            "check_window_width": p.check_window_width,
            "check_window_height": p.check_window_height,
            "check_webgl": p.check_webgl,
            "check_touch_only": p.check_touch,
            "check_ua_family": p.check_ua_family,
            "check_attempts": p.check_attempts,
            "checked_at": p.checked_at,
        }


def _study_trials(session: Session, study_id: int) -> list[tuple[Trial, Participant]]:
    """All trials of the study in export order: participant by enrolment, then position."""
    rows = session.execute(
        select(Trial, Participant)
        .join(Participant, Trial.participant_id == Participant.id)
        .where(Participant.study_id == study_id)
        .order_by(Participant.created_at, Participant.id, Trial.position)
    )
    return [(trial, participant) for trial, participant in rows]


def _trial_key(trial: Trial, context: ExportContext) -> Row:
    return {
        "study": context.study_slug,
        "participant_id": trial.participant_id,
        "trial_id": trial.id,
        "position": trial.position,
        "practice": trial.practice,
        "planner": trial.planner,
        "layout": trial.layout,
        "view": trial.view,
    }


def _answers_by_trial(session: Session, study_id: int) -> dict[str, dict[str, Any]]:
    rows = session.execute(
        select(QuestionnaireAnswer)
        .join(Participant, QuestionnaireAnswer.participant_id == Participant.id)
        .where(Participant.study_id == study_id)
        .order_by(QuestionnaireAnswer.id)
    ).scalars()
    out: dict[str, dict[str, Any]] = {}
    for answer in rows:
        value = answer.value_text if answer.value_text is not None else answer.value_number
        out.setdefault(answer.trial_id, {})[answer.item_id] = value
    return out


def _tlx_raw(answers: Mapping[str, Any]) -> float | None:
    values = [answers.get(item) for item in TLX_ITEMS]
    if any(not isinstance(v, int | float) for v in values):
        return None
    return sum(values) / len(values)  # type: ignore[arg-type]


def trial_rows(session: Session, context: ExportContext) -> Iterator[Row]:
    answers = _answers_by_trial(session, context.study_id)
    for trial, participant in _study_trials(session, context.study_id):
        metrics = trial.metrics or {}
        given = answers.get(trial.id, {})
        duration = (trial.ended_at - trial.started_at).total_seconds() if trial.started_at and trial.ended_at else None
        row: Row = {
            **_participant_fields(participant, context),
            **_trial_key(trial, context),
            "participant_status": participant_store.derived_status(participant, active_since=context.active_since),
            "participant_excluded": participant.excluded_at is not None,
            "seed": trial.seed,
            "status": trial.status,
            "started_at": trial.started_at,
            "ended_at": trial.ended_at,
            "duration_s": duration,
            **{c.name: metrics.get(c.name) for c in METRIC_COLUMNS},
            **{item_column(item.id): given.get(item.id) for item in context.items},
        }
        if context.has_tlx:
            row[TLX_RAW] = _tlx_raw(given)
        yield row


_PAYLOAD_KEYS = frozenset(
    {c.name for c in (*EVENT_PAYLOAD_COLUMNS, *EVENT_TAIL_COLUMNS)} - {"fov_tiles", "extra", "recorded_at"}
) | {"tick"}


def _agent_fields(state: Mapping[str, Any] | None) -> Row:
    out: Row = {}
    agents = (state or {}).get("agents") or []
    for index, name in enumerate(("human", "robot")):
        agent = agents[index] if index < len(agents) and isinstance(agents[index], Mapping) else {}
        pos = agent.get("pos") or (None, None)
        facing = agent.get("facing") or (None, None)
        out |= {
            f"{name}_x": pos[0],
            f"{name}_y": pos[1],
            f"{name}_facing_x": facing[0],
            f"{name}_facing_y": facing[1],
            f"{name}_holding": agent.get("holding"),
        }
    return out


def event_row(key: Row, tick: int, payload: Mapping[str, Any], recorded_at: datetime | None) -> Row:
    """One events.csv row from a stored payload (public: the tests rebuild rows with it)."""
    fov = payload.get("fov")
    extra = {k: v for k, v in payload.items() if k not in _PAYLOAD_KEYS}
    return {
        **key,
        "tick": tick,
        **{k: payload.get(k) for k in _PAYLOAD_KEYS if k != "tick"},
        **_agent_fields(payload.get("state")),
        "fov_tiles": len(fov) if isinstance(fov, list) else None,
        "extra": extra or None,
        "recorded_at": recorded_at,
    }


def event_rows(session: Session, context: ExportContext) -> Iterator[Row]:
    for trial, _participant in _study_trials(session, context.study_id):
        key = _trial_key(trial, context)
        stream = session.execute(
            select(Event.tick, Event.payload, Event.created_at)
            .where(Event.trial_id == trial.id)
            .order_by(Event.tick)
            .execution_options(yield_per=EVENT_BATCH)
        )
        for tick, payload, created_at in stream:
            yield event_row(key, tick, payload or {}, created_at)


def questionnaire_rows(session: Session, context: ExportContext) -> Iterator[Row]:
    kinds = {item.id: item.kind for item in context.items}
    rows = session.execute(
        select(QuestionnaireAnswer, Trial)
        .join(Trial, QuestionnaireAnswer.trial_id == Trial.id)
        .join(Participant, Trial.participant_id == Participant.id)
        .where(Participant.study_id == context.study_id)
        .order_by(Participant.created_at, Participant.id, Trial.position, QuestionnaireAnswer.id)
    )
    for answer, trial in rows:
        yield {
            **_trial_key(trial, context),
            "item_id": answer.item_id,
            "item_kind": kinds.get(answer.item_id),
            "value_number": answer.value_number,
            "value_text": answer.value_text,
            "answered_at": answer.created_at,
        }


# -- files ----------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Table:
    name: str
    row_unit: str
    columns: Callable[[ExportContext], list[Column]]
    rows: Callable[[Session, ExportContext], Iterator[Row]]

    @property
    def filename(self) -> str:
        return f"{self.name}.csv"

    def chunks(self, session: Session, context: ExportContext) -> Iterator[str]:
        return csv_chunks(self.columns(context), self.rows(session, context))


TABLES: dict[str, Table] = {
    "trials": Table("trials", "participant × trial", trial_columns, trial_rows),
    "events": Table("events", "tick of a trial", lambda _c: event_columns(), event_rows),
    "questionnaires": Table(
        "questionnaires",
        "answer (participant × trial × item)",
        lambda _c: questionnaire_columns(),
        questionnaire_rows,
    ),
    "participants": Table("participants", "participant", participant_columns, participant_rows),
}


def write_table(session: Session, context: ExportContext, table: Table, path: Path) -> int:
    """Write one CSV file; returns its number of data rows."""
    rows = 0

    def counted() -> Iterator[Row]:
        nonlocal rows
        for row in table.rows(session, context):
            rows += 1
            yield row

    with path.open("w", encoding="utf-8", newline="") as handle:
        for chunk in csv_chunks(table.columns(context), counted()):
            handle.write(chunk)
    return rows
