"""A model participant plays one trial against the server's own trial state machine, in process.

No sockets, no database and no clock: `server.game.trial_runner.TrialRunner` (the pure state
machine the game loop drives) makes the masked frame, the model participant (bots/mind.py)
answers it exactly as it would over the websocket, and the robot's policy decides with the seed
stream the planner workers use (make_rng(seed, "robot", tick)) and no wall-clock budget. The
participant's input for a frame is applied on the tick that follows it, as on a live server
whose participant answers within a tick. This is the fast path of `steakhouse power`: the same
participant and the same trial rules as a pilot, without the transport.

Differences from a live trial, on purpose: the planner always finishes its decision (a live
server at the study's tick rate may cut it at its budget and log a fallback move), and no frame
is ever dropped.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from steakhouse.agents.base import RobotPolicy
from steakhouse.agents.context import Kitchen
from steakhouse.bots.mind import Choice, ModelMind
from steakhouse.domain.seeding import make_rng
from steakhouse.server.game.trial_runner import DecisionResult, TrialRunner


@dataclass(frozen=True)
class HeadlessTrial:
    rows: list[dict[str, Any]]  # the events-table rows the server would have stored
    frames: list[dict[str, Any]]  # the frames the participant saw (only with keep_frames)
    choices: list[tuple[int, Choice]]  # (tick of the frame, what the participant sent)


def play_trial(
    kitchen: Kitchen,
    policy: RobotPolicy,
    mind: ModelMind,
    *,
    seed: int,
    max_ticks: int,
    keep_frames: bool = False,
    on_frame: Callable[[dict[str, Any], ModelMind], None] | None = None,
) -> HeadlessTrial:
    """Play to the end (all orders delivered or `max_ticks`). `on_frame(frame, mind)` is called
    after the participant took in each frame (for checks)."""
    runner = TrialRunner(kitchen, seed=seed, max_ticks=max_ticks)
    rows: list[dict[str, Any]] = []
    frames: list[dict[str, Any]] = []
    choices: list[tuple[int, Choice]] = []
    while not runner.over:
        frame = runner.frame(status="running")
        choice = mind.on_frame(frame)
        if keep_frames:
            frames.append(frame)
        if on_frame is not None:
            on_frame(frame, mind)
        if choice is not None:
            choices.append((frame["tick"], choice))
            if choice.kind == "subtask":
                runner.pick(choice.value)
            else:
                runner.interrupt(choice.value)
        request = runner.decision_request()
        memory = policy.initial_memory(request.state) if request.fresh_memory else request.memory
        decision = policy.decide(
            request.state, memory, request.events, make_rng(request.seed, "robot", request.tick), None
        )
        result = DecisionResult(request.tick, decision.action, decision.memory, dict(decision.info), 0.0)
        rows.append(runner.advance(runner.human_move(), runner.robot_move(result)))
    last = runner.frame(status="done")
    mind.on_frame(last)
    if keep_frames:
        frames.append(last)
    if on_frame is not None:
        on_frame(last, mind)
    return HeadlessTrial(rows, frames, choices)
