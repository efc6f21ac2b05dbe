"""One model participant over the real protocol: entry, consent, every trial over its
websocket, every questionnaire, the completion code. Reports what it saw.

It only uses what docs/architecture.md promises a browser: the HTTP API with the bearer token and
`WS /ws/trials/{id}?token=`; it sees only the masked frames, and its choices come from them
alone (bots/mind.py). Seeded through domain/seeding.py: the same seed gives the same choices
for the same frames.
"""

from __future__ import annotations

import asyncio
import json
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import httpx
import numpy as np
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.bots.frame_human import FrameHuman
from steakhouse.bots.mind import ModelMind
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.perception.fov import FovConfig

RECONNECTS = 5
CLOSE_RETRY = 4503  # the server's "try again shortly" close code (docs/architecture.md, docs/websocket.md)
RETRY_MAX_S = 2.0
# HTTP answers that mean "not now" (rate limit, database briefly down): wait what the server's
# Retry-After says and ask again, as a browser's participant would, up to this long in all.
HTTP_RETRY_STATUSES = (429, 503)
HTTP_RETRY_TOTAL_S = 120.0
HTTP_RETRY_DEFAULT_S = 1.0
HTTP_DROPPED_RETRIES = 3  # a request whose connection the server closed is sent again this often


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
    http_retries: int = 0  # requests answered 429/503 and asked again after Retry-After
    error: str | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None and self.completion_code is not None

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "ok": self.ok}


class ModelParticipant:
    """`noise`: this participant's probability of a random or late pick (bots/mind.py);
    `kb_delay`: its acknowledgement delay (the study's, for a pilot). `keep_frames` keeps every
    frame and the KB after it, per trial (for checks). `acknowledge`: after its answer to each
    frame, a `{"type": "ping", "tick": N}` (a pilot server's simulated clock waits for it,
    server/game/sim_clock.py). `entry_turn` = (wait, then set): enter the study only after the
    first event is set, and set the second once entered (entries in participant order, so the
    counterbalancing hands out the same orders on every run)."""

    def __init__(
        self,
        base_url: str,
        study: str,
        name: str,
        *,
        seed: int = 0,
        noise: float = 0.0,
        kb_delay: int = 3,
        keep_frames: bool = False,
        trial_timeout: float = 600.0,
        acknowledge: bool = False,
        entry_turn: tuple[asyncio.Event, asyncio.Event] | None = None,
        human: FrameHuman | None = None,
    ) -> None:
        if seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        self.base_url = base_url.rstrip("/")
        self.study, self.name = study, name
        self.seed, self.noise, self.kb_delay = seed, noise, kb_delay
        self.keep_frames = keep_frames
        self.trial_timeout = trial_timeout
        self.acknowledge, self.entry_turn = acknowledge, entry_turn
        # Its simulated human (bots/frame_human.py); without one, greedy with `noise`.
        self.human = human or FrameHuman(noise=noise)
        if self.human.kb_delay is not None:
            self.kb_delay = self.human.kb_delay
        self.frames: dict[str, list[dict[str, Any]]] = {}  # trial id -> every frame (keep_frames)
        self.kbs: dict[str, dict[int, dict[str, str]]] = {}  # trial id -> tick -> KB (keep_frames)
        self.token: str | None = None
        self.rng = make_rng(seed, "participant", 0)  # questionnaire answers
        self.trials_played = 0

    def kitchen_for(self, layout: str) -> Kitchen:
        # The KB needs the kitchen's map (where the stations are), not the FOV: what is in view
        # comes from the frames.
        return kitchen(resolve_layout(layout), FovConfig(), self.kb_delay)

    def mind_for(self, trial: TrialReport) -> ModelMind:
        """A fresh mind per trial (attempt), seeded by participant seed and trial order."""
        self.trials_played += 1
        rng = make_rng(self.seed, "participant", self.trials_played)
        h = self.human
        return ModelMind(self.kitchen_for(trial.layout), rng, h.noise, epsilon=h.epsilon, fov_degrees=h.fov_degrees)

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

    async def _request(
        self, http: httpx.AsyncClient, report: BotReport, method: str, url: str, **kwargs: Any
    ) -> httpx.Response:
        """One API request; a 429 or 503 is asked again after its Retry-After, and a connection
        the server closed under it (its keep-alive timeout racing a reuse of the connection) a
        few times at once (every request the bot makes is safe to repeat: entry resumes, consent
        and identical answers are stored once)."""
        waited = 0.0
        dropped = 0
        while True:
            try:
                response = await http.request(method, url, **kwargs)
            except (httpx.RemoteProtocolError, httpx.ConnectError, httpx.ReadError, httpx.WriteError):
                dropped += 1
                if dropped > HTTP_DROPPED_RETRIES:
                    raise
                report.http_retries += 1
                await asyncio.sleep(0.1 * dropped)
                continue
            if response.status_code not in HTTP_RETRY_STATUSES:
                return response
            wait = retry_after_s(response)
            if waited + wait > HTTP_RETRY_TOTAL_S:
                return response
            report.http_retries += 1
            waited += wait
            await asyncio.sleep(wait)

    async def _run(self, http: httpx.AsyncClient, report: BotReport) -> None:
        async def post(url: str, **kwargs: Any) -> httpx.Response:
            return await self._request(http, report, "POST", url, **kwargs)

        async def get(url: str) -> httpx.Response:
            return await self._request(http, report, "GET", url)

        ids = {"PROLIFIC_PID": self.name, "STUDY_ID": "steakhouse-bots", "SESSION_ID": f"{self.name}-session"}
        if self.entry_turn is not None:
            await self.entry_turn[0].wait()
        try:
            entry = _json(await post(f"/api/studies/{self.study}/participants", json={"external_ids": ids}), 201)
        finally:
            if self.entry_turn is not None:
                self.entry_turn[1].set()  # the next participant's turn, whether this one got in or not
        pid, self.token = entry["participant_id"], entry["token"]
        report.participant_id = pid
        trials = {t["trial_id"]: t for t in entry["trials"]}
        http.headers["Authorization"] = f"Bearer {self.token}"
        _json(await post(f"/api/participants/{pid}/consent"), 200)
        for _ in range(4 * len(trials) + 4):  # each step is taken once; more means a loop
            progress = _json(await get(f"/api/participants/{pid}"), 200)
            step, trial_id = progress["next"]["step"], progress["next"].get("trial_id")
            if step == "complete":
                report.completion_code = progress.get("completion_code")
                if not report.completion_code:
                    raise BotError("finished without a completion code")
                return
            if step == "consent":
                _json(await post(f"/api/participants/{pid}/consent"), 200)
            elif step == "trial":
                info = trials[trial_id]
                trial = TrialReport(trial_id=trial_id, practice=info["practice"], layout=info["layout"])
                report.trials.append(trial)
                await asyncio.wait_for(self.play(trial), self.trial_timeout)
            elif step == "questionnaire":
                detail = _json(await get(f"/api/trials/{trial_id}"), 200)
                answers = questionnaire_answers(detail["questionnaire_items"], self.rng)
                response = await post(f"/api/trials/{trial_id}/questionnaire", json={"answers": answers})
                if response.status_code not in (200, 201):
                    raise BotError(f"questionnaire refused: {response.status_code} {response.text}")
                report.questionnaires += 1
            else:
                raise BotError(f"unknown next step {step!r}")
        raise BotError("the participant flow did not reach the completion code")

    async def play(self, trial: TrialReport) -> None:
        """Play one trial to its `trial_end`, reconnecting if the socket drops."""
        mind = self.mind_for(trial)
        start = time.monotonic()
        visible_total = 0
        while trial.end is None:
            try:
                async with connect(self.ws_url(trial.trial_id), max_size=2**22, open_timeout=30) as ws:
                    waiting = False  # on the ready step: the round has not started
                    async for raw in ws:
                        message = json.loads(raw)
                        kind = message.get("type")
                        if kind == "round_ready":  # a model participant is ready at once
                            waiting = True
                            await ws.send(json.dumps({"type": "ready"}))
                        elif kind == "round_start":
                            waiting = False
                            if self.acknowledge and trial.last_tick is not None:
                                # The frame shown on the ready step is the one the first tick waits for.
                                await ws.send(json.dumps({"type": "ping", "tick": trial.last_tick}))
                        elif kind == "frame":
                            visible_total += len(message["visible"])
                            self._saw(trial, message)
                            choice = mind.on_frame(message)
                            if self.keep_frames:
                                kb = mind.knowledge.kb.to_dict(mind.kitchen.knowledge.vars)
                                self.kbs.setdefault(trial.trial_id, {})[message["tick"]] = kb
                            if message["status"] != "running" or waiting:
                                continue
                            if choice is not None:
                                await ws.send(json.dumps(choice.message()))
                                if choice.kind == "subtask":
                                    trial.picks += 1
                                else:
                                    trial.interrupts += 1
                            if self.acknowledge:
                                await ws.send(json.dumps({"type": "ping", "tick": message["tick"]}))
                        elif kind == "trial_end":
                            trial.end = message
                            break
                        elif kind == "error":
                            code = str(message.get("code"))
                            trial.errors[code] = trial.errors.get(code, 0) + 1
                            if code in (
                                "forbidden",
                                "unauthorized",
                                "not_current_trial",
                                "planner_unavailable",
                                "trial_interrupted",
                                "consent_required",
                            ):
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


def retry_after_s(response: httpx.Response) -> float:
    """The response's Retry-After in seconds (delta-seconds form; a date or garbage: the default)."""
    try:
        return max(0.0, float(response.headers.get("Retry-After", HTTP_RETRY_DEFAULT_S)))
    except ValueError:
        return HTTP_RETRY_DEFAULT_S


def _json(response: httpx.Response, expected: int) -> dict[str, Any]:
    if response.status_code != expected:
        raise BotError(f"{response.request.method} {response.request.url.path}: {response.status_code} {response.text}")
    return response.json()


def questionnaire_answers(items: list[dict[str, Any]], rng: np.random.Generator) -> dict[str, Any]:
    """Valid answers to the trial's items: a scale point on the step grid, a short text; an
    optional text box left empty is sent as null, as the page sends it."""
    answers: dict[str, Any] = {}
    for item in items:
        if item.get("kind") == "text":
            required = item.get("required")
            answers[item["id"]] = "model participant"[: int(item.get("max_length", 1000))] if required else None
            continue
        lo, hi, step = int(item["min"]), int(item["max"]), int(item.get("step", 1))
        answers[item["id"]] = lo + step * int(rng.integers((hi - lo) // step + 1))
    return answers
