"""The one rule for text a client sends: control characters are refused (422 naming the field),
except in a participant's free-text answer, which is never refused and gets a reversible escape.

Why: PostgreSQL stores no NUL in a text column nor a JSONB value (`\\u0000`), so a NUL in a
recruitment id was a 500 there and fine on SQLite. The rule is checked here, in the schemas, so
both databases see the same text and a refused request never reaches (or breaks) a connection.

- `Line` (ids, keys, names): no C0 control character (U+0000-U+001F), no DEL (U+007F).
- `Multiline` (an exclusion reason, a study's TOML): the same, but tab, LF and CR are allowed.
- `FreeText` (a participant's questionnaire answer): never refused; `escape_free_text` maps
  each control character a `Multiline` refuses to its Unicode control picture (NUL -> U+2400
  "␀", DEL -> U+2421 "␡"), and a character of the Control Pictures block (U+2400-U+243F) that
  the participant typed themselves is kept, prefixed by U+2426 "␦" (a picture no control maps
  to), so `unescape_free_text` gives back exactly what was sent. Text with neither (all real
  text) is stored as it came.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, Field

_LINE_BREAKS = frozenset("\t\n\r")
# The C0 controls and DEL: what a JSON string or URL can carry that no keyboard types.
_CONTROLS = frozenset(chr(c) for c in (*range(0x20), 0x7F))
_PICTURES_START, _PICTURES_END = 0x2400, 0x243F  # Unicode's Control Pictures block
_PICTURE_OF_DEL = 0x2421
# Not the picture of any control character (those are U+2400-U+241F and U+2421).
ESCAPE_MARK = "\u2426"


def control_in(text: str, *, allow: frozenset[str] = frozenset()) -> str | None:
    """The first control character of `text` not in `allow`, or None."""
    for char in text:
        if char in _CONTROLS and char not in allow:
            return char
    return None


def _message(char: str) -> str:
    return f"must not contain control characters (found U+{ord(char):04X})"


# Checked on the text as sent (before validators): a field that strips its blanks would
# otherwise quietly drop some controls (Python counts U+001C-U+001F as whitespace).
def _no_controls(value: object) -> object:
    char = control_in(value) if isinstance(value, str) else None
    if char is not None:
        raise ValueError(_message(char))
    return value


def _no_controls_but_breaks(value: object) -> object:
    char = control_in(value, allow=_LINE_BREAKS) if isinstance(value, str) else None
    if char is not None:
        raise ValueError(_message(char))
    return value


def _picture(char: str) -> str:
    code = ord(char)
    return chr(_PICTURE_OF_DEL if code == 0x7F else _PICTURES_START + code)


def _is_picture(char: str) -> bool:
    return _PICTURES_START <= ord(char) <= _PICTURES_END


def escape_free_text(text: str) -> str:
    """The stored form of a participant's free text (see the module doc); reversible."""
    if not any(c in _CONTROLS or _is_picture(c) for c in text):
        return text
    out: list[str] = []
    for char in text:
        if char in _CONTROLS and char not in _LINE_BREAKS:
            out.append(_picture(char))
        elif _is_picture(char):
            out.append(ESCAPE_MARK + char)
        else:
            out.append(char)
    return "".join(out)


def unescape_free_text(stored: str) -> str:
    """What the participant sent, from `escape_free_text`'s output."""
    out: list[str] = []
    chars = iter(stored)
    for char in chars:
        if char == ESCAPE_MARK:
            out.append(next(chars, ""))
        elif _is_picture(char):
            code = ord(char)
            out.append("\x7f" if code == _PICTURE_OF_DEL else chr(code - _PICTURES_START))
        else:
            out.append(char)
    return "".join(out)


def json_controls(value: Any, path: tuple[str | int, ...] = ()) -> tuple[tuple[str | int, ...], str] | None:
    """Where in a JSON value (keys included) the first refused control character is, and which;
    line breaks are allowed in values (a study config's texts hold paragraphs), not in keys."""
    if isinstance(value, str):
        char = control_in(value, allow=_LINE_BREAKS)
        return (path, char) if char is not None else None
    if isinstance(value, Mapping):
        for key, item in value.items():
            char = control_in(str(key))
            if char is not None:
                return (*path, str(key)), char
            found = json_controls(item, (*path, str(key)))
            if found is not None:
                return found
    elif isinstance(value, list | tuple):
        for index, item in enumerate(value):
            found = json_controls(item, (*path, index))
            if found is not None:
                return found
    return None


def _json_without_controls(value: dict[str, Any]) -> dict[str, Any]:
    found = json_controls(value)
    if found is not None:
        where, char = found
        raise ValueError(f"{'.'.join(map(str, where)) or 'a key'}: {_message(char)}")
    return value


# The rule also goes into the OpenAPI document (a pattern: schema only, the validators above give
# the message), so a client — or schemathesis — knows what is accepted without trying.
Line = Annotated[str, BeforeValidator(_no_controls), Field(json_schema_extra={"pattern": r"^[^\x00-\x1F\x7F]*$"})]
Multiline = Annotated[
    str,
    BeforeValidator(_no_controls_but_breaks),
    Field(json_schema_extra={"pattern": r"^[^\x00-\x08\x0B\x0C\x0E-\x1F\x7F]*$"}),
]
FreeText = Annotated[str, AfterValidator(escape_free_text)]
JsonObject = Annotated[dict[str, Any], AfterValidator(_json_without_controls)]
