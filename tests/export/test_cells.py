"""Cell formatting: formula neutralisation, kinds, chunked CSV that parses back."""

from __future__ import annotations

import csv
import io
import math
from datetime import UTC, datetime, timedelta, timezone

import pytest
from steakhouse.store.export import CHUNK_ROWS, csv_chunks, format_cell, neutralise
from steakhouse.store.export_columns import Column


@pytest.mark.parametrize("start", ["=", "+", "-", "@", "\t", "\r"])
def test_every_formula_start_is_neutralised(start: str) -> None:
    assert neutralise(f"{start}cmd") == f"'{start}cmd"
    assert format_cell(Column("x", "text", ""), f"{start}cmd") == f"'{start}cmd"


@pytest.mark.parametrize(
    "text",
    [
        " =cmd",  # blanks a spreadsheet trims first
        "\u00a0\u3000+cmd",
        "\ufeff=cmd",  # a byte-order mark
        "\u200b@cmd",  # zero-width space
        "\ufeff \t-cmd",
        "\uff1dcmd",  # fullwidth = + - @
        "\uff0bcmd",
        "\uff0dcmd",
        "\uff20cmd",
        "\ufe66cmd",  # small equals sign
        "\u2212cmd",  # minus sign
        " \uff1dcmd",
    ],
)
def test_formula_starts_behind_skipped_or_lookalike_characters_are_neutralised(text: str) -> None:
    assert neutralise(text) == "'" + text


@pytest.mark.parametrize("text", ["plain", "p_0001", " not a formula", "\ufeffplain", "'already", "", "1e5", "ü=1"])
def test_other_text_is_left_alone(text: str) -> None:
    assert neutralise(text) == text


def test_numbers_keep_their_sign_and_missing_is_empty() -> None:
    integer, number = Column("i", "integer", ""), Column("n", "number", "")
    assert format_cell(integer, -1) == "-1"
    assert format_cell(number, -0.25) == "-0.25"
    assert format_cell(number, 3) == "3"
    assert format_cell(number, 0.1 + 0.2) == repr(0.1 + 0.2)  # shortest exact round trip
    assert format_cell(number, math.nan) == "" and format_cell(number, None) == ""
    assert format_cell(integer, None) == ""


def test_other_kinds() -> None:
    assert format_cell(Column("b", "boolean", ""), True) == "true"
    assert format_cell(Column("b", "boolean", ""), False) == "false"
    plus_two = datetime(2025, 1, 31, 14, 0, 0, 5, tzinfo=timezone(timedelta(hours=2)))
    assert format_cell(Column("d", "datetime", ""), plus_two) == "2025-01-31T12:00:00.000005Z"
    assert format_cell(Column("j", "json", ""), {"a": [1, None]}) == '{"a":[1,null]}'
    # A JSON scalar can start like a formula too; JSON columns are text to a spreadsheet.
    assert format_cell(Column("j", "json", ""), -1) == "'-1"
    # A value of the wrong kind becomes (neutralised) text rather than failing the export.
    assert format_cell(Column("i", "integer", ""), "=oops") == "'=oops"
    assert format_cell(Column("d", "datetime", ""), datetime(2025, 1, 1, tzinfo=UTC)).endswith("Z")


def test_chunks_are_bounded_and_parse_back_to_the_rows() -> None:
    columns = [Column("id", "integer", ""), Column("text", "text", "")]
    rows = [{"id": i, "text": f'line {i}, "q"\nnext'} for i in range(CHUNK_ROWS * 2 + 7)]
    chunks = list(csv_chunks(columns, iter(rows)))
    assert len(chunks) == 3
    parsed = list(csv.DictReader(io.StringIO("".join(chunks))))
    assert [int(r["id"]) for r in parsed] == [r["id"] for r in rows]
    assert parsed[5]["text"] == rows[5]["text"]
