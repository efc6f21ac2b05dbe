"""One scripted participant over the real protocol: entry, consent, every trial over its
websocket, every questionnaire, the completion code. Reports what it saw.

It only uses what DESIGN.md promises a browser: the HTTP API with the bearer token and
`WS /ws/trials/{id}?token=`; it sees only the masked frames.
"""

from __future__ import annotations

import asyncio
import json
import random
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import httpx
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from steakhouse.bots.policy import BotPolicy, questionnaire_answers

RECONNECTS = 5
CLOSE_RETRY = 4503  # the server's "try again shortly" close code (DESIGN.md, docs/websocket.md)
RETRY_MAX_S = 2.0


class BotError(RuntimeError):
    pass


@dataclass
class TrialReport:
    trial_id: str
    practice: bool
    layout: str
    frames: int = 0
    first_tick: int | None = None
    last_tick: int | None = None
    robot_seen: int = 0  # frames where the robot was in view
    visible_tiles_mean: float = 0.0
    picks: int = 0
    interrupts: int = 0
    errors: dict[str, int] = field(default_factory=dict)
    reconnects: int = 0
    retries: int = 0  # sockets closed with CLOSE_RETRY (the trial owned elsewhere for now)
    end: dict[str, Any] | None = None  # the trial_end message
    seconds: float = 0.0


@dataclass
class BotReport:
    name: str
    participant_id: str | None = None
    completion_code: str | None = None
    trials: list[TrialReport] = field(default_factory=list)
    questionnaires: int = 0
    error: str | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None and self.completion_code is not None

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "ok": self.ok}


class ScriptedParticipant:
    def __init__(
        self,
        base_url: str,
        study: str,
        name: str,
        *,
        seed: int = 0,
        interrupt_rate: float = 0.02,
        keep_frames: bool = False,
        trial_timeout: float = 600.0,
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.study, self.name = study, name
        self.seed, self.interrupt_rate = seed, interrupt_rate
        self.keep_frames = keep_frames
        self.trial_timeout = trial_timeout
        self.frames: dict[str, list[dict[str, Any]]] = {}  # trial id -> every frame (keep_frames)
        self.token: str | None = None
        self.rng = random.Random(seed)

    def ws_url(self, trial_id: str) -> str:
        return self.base_url.replace("http", "ws", 1) + f"/ws/trials/{trial_id}?token={self.token}"

    async def run(self) -> BotReport:
        report = BotReport(name=self.name)
        start = time.monotonic()
        try:
            async with httpx.AsyncClient(base_url=self.base_url, timeout=30.0) as http:
                await self._run(http, report)
        except Exception as exc:
            report.error = f"{type(exc).__name__}: {exc}"
        report.seconds = round(time.monotonic() - start, 3)
        return report

    async def _run(self, http: httpx.AsyncClient, report: BotReport) -> None:
        ids = {"PROLIFIC_PID": self.name, "STUDY_ID": "steakhouse-bots", "SESSION_ID": f"{self.name}-session"}
        entry = _json(await http.post(f"/api/studies/{self.study}/participants", json={"external_ids": ids}), 201)
        pid, self.token = entry["participant_id"], entry["token"]
        report.participant_id = pid
        trials = {t["trial_id"]: t for t in entry["trials"]}
        http.headers["Authorization"] = f"Bearer {self.token}"
        _json(await http.post(f"/api/participants/{pid}/consent"), 200)
        for _ in range(4 * len(trials) + 4):  # each step is taken once; more means a loop
            progress = _json(await http.get(f"/api/participants/{pid}"), 200)
            step, trial_id = progress["next"]["step"], progress["next"].get("trial_id")
            if step == "complete":
                report.completion_code = progress.get("completion_code")
                if not report.completion_code:
                    raise BotError("finished without a completion code")
                return
            if step == "consent":
                _json(await http.post(f"/api/participants/{pid}/consent"), 200)
            elif step == "trial":
                info = trials[trial_id]
                trial = TrialReport(trial_id=trial_id, practice=info["practice"], layout=info["layout"])
                report.trials.append(trial)
                await asyncio.wait_for(self.play(trial), self.trial_timeout)
            elif step == "questionnaire":
                detail = _json(await http.get(f"/api/trials/{trial_id}"), 200)
                answers = questionnaire_answers(detail["questionnaire_items"], self.rng)
                response = await http.post(f"/api/trials/{trial_id}/questionnaire", json={"answers": answers})
                if response.status_code not in (200, 201):
                    raise BotError(f"questionnaire refused: {response.status_code} {response.text}")
                report.questionnaires += 1
            else:
                raise BotError(f"unknown next step {step!r}")
        raise BotError("the participant flow did not reach the completion code")

    async def play(self, trial: TrialReport) -> None:
        """Play one trial to its `trial_end`, reconnecting if the socket drops."""
        policy = BotPolicy(seed=self.rng.randrange(2**31), interrupt_rate=self.interrupt_rate)
        start = time.monotonic()
        visible_total = 0
        while trial.end is None:
            try:
                async with connect(self.ws_url(trial.trial_id), max_size=2**22, open_timeout=30) as ws:
                    async for raw in ws:
                        message = json.loads(raw)
                        kind = message.get("type")
                        if kind == "frame":
                            visible_total += len(message["visible"])
                            self._saw(trial, message)
                            if message["status"] != "running":
                                continue
                            choice = policy.choose(message)
                            if choice is not None:
                                await ws.send(json.dumps(choice.message()))
                                if choice.kind == "subtask":
                                    trial.picks += 1
                                else:
                                    trial.interrupts += 1
                        elif kind == "trial_end":
                            trial.end = message
                            break
                        elif kind == "error":
                            code = str(message.get("code"))
                            trial.errors[code] = trial.errors.get(code, 0) + 1
                            if code in ("forbidden", "unauthorized", "not_current_trial", "planner_unavailable",
                                        "trial_interrupted", "consent_required"):
                                raise BotError(f"server refused the trial: {code}: {message.get('message')}")
            except (ConnectionClosed, OSError) as exc:
                if trial.end is not None:
                    break
                if isinstance(exc, ConnectionClosed) and exc.rcvd is not None and exc.rcvd.code == CLOSE_RETRY:
                    # Another instance owns the trial for now (or the database is down): the
                    # documented "try again" code, retried with backoff until the trial timeout.
                    trial.retries += 1
                    await asyncio.sleep(min(RETRY_MAX_S, 0.1 * 2 ** min(trial.retries, 6)))
                    continue
                trial.reconnects += 1
                if trial.reconnects > RECONNECTS:
                    raise BotError(f"lost the trial socket {trial.reconnects} times: {exc}") from exc
                await asyncio.sleep(0.2 * trial.reconnects)
        trial.visible_tiles_mean = round(visible_total / trial.frames, 2) if trial.frames else 0.0
        trial.seconds = round(time.monotonic() - start, 3)

    def _saw(self, trial: TrialReport, frame: dict[str, Any]) -> None:
        trial.frames += 1
        if trial.first_tick is None:
            trial.first_tick = frame["tick"]
        trial.last_tick = frame["tick"]
        trial.robot_seen += frame["robot"] is not None
        if self.keep_frames:
            self.frames.setdefault(trial.trial_id, []).append(frame)


def _json(response: httpx.Response, expected: int) -> dict[str, Any]:
    if response.status_code != expected:
        raise BotError(f"{response.request.method} {response.request.url.path}: {response.status_code} {response.text}")
    return response.json()
