"""The newest socket always plays the trial: a socket dropped right after its handshake, then a
new one at once, 100 times; the new one is never told it was `replaced` (issue 13 defect 2:
before, the dead socket's slower token check took the trial back in ~1 of 5 tries)."""

from __future__ import annotations

import asyncio
import secrets

from websockets.exceptions import ConnectionClosed

from tests.server.wsclient import enter_and_consent, open_socket, recv, trial_ws
from tests.utils.server import LiveServer

TRIES = 100


def test_a_socket_dropped_after_its_handshake_never_replaces_the_next_one(ws_server: LiveServer) -> None:
    def new_trial() -> str:
        entry = enter_and_consent(ws_server, "wstest", f"newest-{secrets.token_hex(4)}")
        return trial_ws(ws_server, entry["trials"][0]["trial_id"], entry["token"])

    async def go() -> tuple[int, int, int, list[str]]:
        url = new_trial()
        wrong, played, ended, problems = 0, 0, 0, []
        previous = None
        for _ in range(TRIES):
            dropped = await open_socket(url)
            dropped.transport.abort()  # no close handshake: the server just sees the TCP go
            if previous is not None:
                previous.transport.abort()
            socket = await open_socket(url)
            frames, used_up = 0, False
            try:
                while frames < 2:  # the attach frame, then one tick: the dropped one has attached or lost by now
                    message = await recv(socket, 20.0)
                    if message["type"] == "frame":
                        frames += 1
                    elif message["type"] == "trial_end":  # this trial is used up: a fresh one
                        used_up = True
                        break
                    elif message["type"] == "error":
                        wrong += message["code"] == "replaced"
                        used_up |= message["code"] == "trial_finished"  # it ended between two tries
                        problems.append(message["code"])
            except ConnectionClosed:
                wrong += socket.close_code == 4000
                used_up |= socket.close_code == 4409
                problems.append(f"closed {socket.close_code}")
            if used_up:
                url = new_trial()
                ended += frames == 0
            played += frames > 0
            previous = socket
        if previous is not None:
            await previous.close()
        return wrong, played, ended, problems

    wrong, played, ended, problems = asyncio.run(go())
    assert wrong == 0, problems
    # Every new socket got its frame, bar a try that met its trial's end (then a fresh trial).
    assert played + ended == TRIES and ended <= 3, problems
