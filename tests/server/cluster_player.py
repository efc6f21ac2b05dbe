"""A participant for the cluster tests: enters through the proxy, plays one trial to its end
whatever happens to the instances (reconnecting on drops, with backoff on 4503 "try again"),
and records which ticks each of its sockets saw, so a test can count the ticks a crash lost."""

from __future__ import annotations

import asyncio
import json
import random
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

import httpx
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed, InvalidStatus

CLOSE_RETRY = 4503


@dataclass
class Played:
    pid: str
    trial_id: str = ""
    sessions: list[list[int]] = field(default_factory=list)  # per socket: the frame ticks it saw
    closes: list[int | None] = field(default_factory=list)
    end: dict[str, Any] | None = None
    errors: list[str] = field(default_factory=list)

    @property
    def ticks_seen(self) -> int:
        return sum(len(s) for s in self.sessions)

    def lost_ticks(self) -> list[int]:
        """Per reconnect: the ticks seen before it that the next socket played again (a crash
        loses the ticks after the last stored one; a clean pause loses none)."""
        played = [s for s in self.sessions if s]
        return [max(0, max(a) - b[0]) for a, b in pairwise(played)]


STUDY = """
slug = "{slug}"
title = "cluster test"
horizon = {horizon}
disconnect_grace_s = 60
consent = "Test consent."
instructions = "Test instructions."

[factors]
planner = ["greedy"]
layout = ["{layout}"]

[questionnaire]
preset = "none"

[completion]
code = "CLUSTER-OK"
"""


def write_study(directory: Path, slug: str, horizon: int, layout: str = "practice") -> None:
    """A one-trial study (greedy robot, no questionnaire)."""
    text = STUDY.format(slug=slug, horizon=horizon, layout=layout)
    (directory / f"{slug}.toml").write_text(text, encoding="utf-8")


async def enter(http: httpx.AsyncClient, study: str, pid: str) -> tuple[str, str]:
    for attempt in range(20):  # an instance may be mid-restart: the proxy mostly hides it
        try:
            ids = {"external_ids": {"PROLIFIC_PID": pid}}
            response = await http.post(f"/api/studies/{study}/participants", json=ids)
            if response.status_code == 201:
                entry = response.json()
                consent = await http.post(
                    f"/api/participants/{entry['participant_id']}/consent",
                    headers={"Authorization": f"Bearer {entry['token']}"},
                )
                if consent.status_code == 200:
                    return entry["trials"][0]["trial_id"], entry["token"]
        except httpx.TransportError:
            pass
        await asyncio.sleep(0.2 * (attempt + 1))
    raise RuntimeError(f"{pid}: could not enter the study")


async def play(
    base_url: str, study: str, record: Played, *, seed: int = 0, timeout: float = 180.0, moves: float = 0.05
) -> Played:
    """Play to the trial's end; `moves`: the chance per frame of a random step (0: idle)."""
    pid = record.pid
    rng = random.Random(seed)
    async with httpx.AsyncClient(base_url=base_url, timeout=30.0) as http:
        record.trial_id, token = await enter(http, study, pid)
    url = base_url.replace("http://", "ws://", 1) + f"/ws/trials/{record.trial_id}?token={token}"
    retries = 0

    async def one_socket() -> None:
        nonlocal retries
        seen: list[int] = []
        record.sessions.append(seen)
        try:
            async with connect(url, open_timeout=10, max_size=2**22) as ws:
                async for raw in ws:
                    message = json.loads(raw)
                    if message["type"] == "frame":
                        seen.append(message["tick"])
                        retries = 0
                        if message["status"] == "running" and rng.random() < moves:
                            move = rng.choice(["up", "down", "left", "right"])
                            await ws.send(json.dumps({"type": "interrupt", "action": move}))
                    elif message["type"] == "trial_end":
                        record.end = message
                        return
                    elif message["type"] == "error":
                        record.errors.append(message["code"])
            record.closes.append(ws.close_code)
        except (ConnectionClosed, InvalidStatus, OSError, TimeoutError) as exc:
            record.closes.append(getattr(getattr(exc, "rcvd", None), "code", None))
        retries += 1
        await asyncio.sleep(min(2.0, 0.05 * 2 ** min(retries, 6)) * (0.5 + rng.random() / 2))

    async def until_end() -> None:
        while record.end is None:
            await one_socket()

    await asyncio.wait_for(until_end(), timeout)
    return record
