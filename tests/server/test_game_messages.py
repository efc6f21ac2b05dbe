"""Client message validation: each refusal has its own error code."""

from __future__ import annotations

import json

import pytest
from steakhouse.server.game.messages import (
    MAX_MESSAGE_BYTES,
    InterruptMessage,
    MessageError,
    PingMessage,
    SubtaskMessage,
    parse_client_message,
)


def test_valid_messages_parse() -> None:
    assert parse_client_message('{"type":"subtask","name":"pickup_meat"}') == SubtaskMessage(
        type="subtask", name="pickup_meat"
    )
    assert parse_client_message('{"type":"interrupt","action":"interact"}') == InterruptMessage(
        type="interrupt", action="interact"
    )
    assert isinstance(parse_client_message('{"type":"ping"}'), PingMessage)


@pytest.mark.parametrize(
    ("raw", "code"),
    [
        ("{not json", "malformed"),
        ("[1, 2]", "malformed"),
        ('"subtask"', "malformed"),
        (b'{"type":"ping"}', "malformed"),
        (None, "malformed"),
        ('{"name":"pickup_meat"}', "unknown_type"),
        ('{"type":"teleport"}', "unknown_type"),
        ('{"type":"subtask"}', "invalid_message"),
        ('{"type":"subtask","name":3}', "invalid_message"),
        ('{"type":"subtask","name":"pickup_meat","extra":1}', "invalid_message"),
        ('{"type":"subtask","name":"make_coffee"}', "unknown_subtask"),
        ('{"type":"interrupt","action":"jump"}', "unknown_action"),
        ('{"type":"interrupt","action":"UP"}', "unknown_action"),
        ('{"type":"interrupt"}', "invalid_message"),
        (json.dumps({"type": "ping", "pad": "x" * MAX_MESSAGE_BYTES}), "too_large"),
        ("[" * 100_000, "too_large"),
    ],
)
def test_refusals_carry_a_code(raw: str | bytes | None, code: str) -> None:
    with pytest.raises(MessageError) as info:
        parse_client_message(raw)
    assert info.value.code == code
    assert info.value.message


def test_deeply_nested_json_under_the_size_limit_is_malformed_not_a_crash() -> None:
    with pytest.raises(MessageError) as info:
        parse_client_message("[" * 2000 + "]" * 2000)
    assert info.value.code == "malformed"
