"""The model participant: a person's choices in the game, from the masked frames alone (pure, seeded).

It plays as the paper's participants did: it picks subtasks (the avatar walks there by itself) and
sends an `interrupt` when what it is doing turns out pointless. Everything it knows comes from
its frames:

- **Its KB** is built by the perception code itself (`KnowledgeModel.see`, the function the
  server's KB update runs on): each frame's `visible` tiles give the status of the grills, boards
  and sinks in view, the frame's `robot` (present only when in view) what the robot holds, and
  `human_action` (its own last move) says when its own interact made a station's state known at
  once. The `kb_delay` rule is applied per tick; a tick with no frame (dropped by a slow socket)
  counts as a tick of not looking. The static kitchen map (where the stations are) comes from the
  layout file, as a participant knows the kitchen from the instructions and practice.
- **Its choice** is the simulated human's greedy rule (`agents.human_model.choose_subtask`) on
  that KB, ties broken at random with its own generator: the rule the robot's planner assumes.
- **Interrupts**: while a subtask runs, if the rule on the current KB now wants another one (a
  station found taken, a carried object to set down, the subtask made pointless), it sends an
  `interrupt` ("stay": halt) and picks anew on the next frame. A subtask it picked at random is
  kept until it becomes infeasible (agents.belief.feasible), not merely unpreferred.
- **Noise** (human variability): at each pick, with probability `noise`, either a random pick
  among the feasible subtasks offered, or a late pick (it idles 1..LATE_MAX ticks first), half
  and half.

All randomness comes from the numpy Generator it is given (domain/seeding.py).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from steakhouse.agents.belief import feasible
from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import choose_subtask
from steakhouse.domain import subtasks
from steakhouse.domain.layout import Pos
from steakhouse.perception.fov import FovConfig, in_cone
from steakhouse.perception.knowledge import (
    ROBOT_VAR,
    KnowledgeBase,
    board_status,
    grill_status,
    sink_status,
)

LATE_MAX = 8  # most ticks a late pick idles before choosing
HALT = "stay"  # the interrupt action that halts the current subtask
TRAIT_BINS = 6


def noise_levels(mean: float, bins: int = TRAIT_BINS) -> tuple[float, ...]:
    """The noise levels participants are drawn from, equally likely: the midpoints of `bins`
    equal slices of a uniform distribution on [0, 2·mean] (capped at 1), so the average
    participant has noise `mean` and participants differ from each other."""
    if not 0.0 <= mean <= 1.0:
        raise ValueError(f"noise must be in [0, 1], got {mean}")
    if bins < 1:
        raise ValueError(f"need at least one trait bin, got {bins}")
    return tuple(min(1.0, 2.0 * mean * (b + 0.5) / bins) for b in range(bins))


@dataclass(frozen=True, slots=True)
class Choice:
    kind: Literal["subtask", "interrupt"]
    value: str

    def message(self) -> dict[str, str]:
        """The websocket message (docs/architecture.md client → server contract)."""
        if self.kind == "subtask":
            return {"type": "subtask", "name": self.value}
        return {"type": "interrupt", "action": self.value}


def frame_view(kitchen: Kitchen, frame: Mapping[str, Any]) -> tuple[tuple[str | None, ...], dict[int, str]]:
    """What a frame shows of each KB variable: (view, known) for `KnowledgeModel.see`.

    view[i] is the status of variable i as shown (None: not in the frame); `known` holds the
    station the human's own interact just touched (the faced tile, when `human_action` is
    "interact" and that tile is a tracked station in view).
    """
    km = kitchen.knowledge
    layout = kitchen.layout
    shown: dict[Pos, Mapping[str, Any]] = {}
    for tile in frame["visible"]:
        station = tile.get("station")
        if station is not None:
            shown[(int(tile["pos"][0]), int(tile["pos"][1]))] = station
    robot = frame.get("robot")
    view: list[str | None] = []
    for var in km.vars:
        if var.pos is None:
            view.append(None if robot is None else (robot.get("holding") or "nothing"))
            continue
        station = shown.get(var.pos)
        if station is None:
            view.append(None)
            continue
        progress = station.get("progress")
        if var.kind == "grill":
            view.append(grill_status(progress, layout.cook_time))
        elif var.kind == "board":
            view.append(board_status(progress, layout.chop_time))
        else:
            view.append(sink_status(progress, layout.wash_time))
    known: dict[int, str] = {}
    if frame.get("human_action") == "interact":
        human = frame["human"]
        faced = (human["pos"][0] + human["facing"][0], human["pos"][1] + human["facing"][1])
        for i, var in enumerate(km.vars):
            if var.pos == faced and view[i] is not None:
                known[i] = view[i]  # type: ignore[assignment]
    return tuple(view), known


class FrameKnowledge:
    """A KB kept from frames only, tick by tick."""

    def __init__(self, kitchen: Kitchen, fov_degrees: float | None = None) -> None:
        self.kitchen = kitchen
        # Its own cone inside the frame's (a participant who attends to less than the screen shows).
        self.cone = None if fov_degrees is None else FovConfig(degrees=fov_degrees)
        km = kitchen.knowledge
        n = len(km.vars)
        # The kitchen starts empty and known to be so (perception/knowledge.py), the robot
        # empty-handed: the same start the server's KB has.
        start = tuple("nothing" if v.pos is None else "empty" for v in km.vars)
        self.kb = KnowledgeBase(start, (None,) * n, (0,) * n)
        self.tick: int | None = None  # tick of the last frame taken in
        self._robot = next(i for i, v in enumerate(km.vars) if v.key == ROBOT_VAR)

    @property
    def partner_holding(self) -> str:
        return self.kb.values[self._robot]

    def observe(self, frame: Mapping[str, Any]) -> bool:
        """Take in a frame; False (and no change) for a frame of a tick already seen or of the
        start (tick 0 shows the world before any step: nothing has been looked at yet)."""
        tick = int(frame["tick"])
        if tick == 0 or (self.tick is not None and tick <= self.tick):
            return False
        km = self.kitchen.knowledge
        blind = tuple(None for _ in km.vars)
        # Ticks without a frame (a dropped frame): not looking, which resets every streak.
        previous = 0 if self.tick is None else self.tick
        if tick > previous + 1:
            self.kb = km.see(self.kb, blind)
        view, known = frame_view(self.kitchen, frame if self.cone is None else narrowed(frame, self.cone))
        self.kb = km.see(self.kb, view, known)
        self.tick = tick
        return True


def narrowed(frame: Mapping[str, Any], cone: FovConfig) -> dict[str, Any]:
    """The frame as a participant with the narrower `cone` takes it in: tiles and robot outside
    its cone (centred on its facing, its own tile always seen) dropped."""
    human = frame["human"]
    pos = (int(human["pos"][0]), int(human["pos"][1]))
    facing = (float(human["facing"][0]), float(human["facing"][1]))

    def seen(tile: Any) -> bool:
        at = (int(tile[0]), int(tile[1]))
        return at == pos or in_cone(pos, facing, at, cone)

    robot = frame.get("robot")
    return {
        **frame,
        "visible": [t for t in frame["visible"] if seen(t["pos"])],
        "robot": robot if robot is not None and seen(robot["pos"]) else None,
    }


class ModelMind:
    """One model participant's decisions in one trial. `epsilon`: a random offered subtask at a
    pick with this probability (the `epsilon` human); `fov_degrees`: its own cone inside the
    frame's (the `mismatch` human; its KB delay is the kitchen's)."""

    def __init__(
        self,
        kitchen: Kitchen,
        rng: np.random.Generator,
        noise: float = 0.0,
        *,
        epsilon: float = 0.0,
        fov_degrees: float | None = None,
    ) -> None:
        if not 0.0 <= noise <= 1.0 or not 0.0 <= epsilon <= 1.0:
            raise ValueError(f"noise and epsilon must be in [0, 1], got {noise} and {epsilon}")
        self.kitchen, self.rng, self.noise, self.epsilon = kitchen, rng, noise, epsilon
        self.knowledge = FrameKnowledge(kitchen, fov_degrees)
        self.random_pick: str | None = None  # the running subtask, when it was a random pick
        self.idle_until = -1  # a late pick: no choice before this tick
        self.waited = False  # the late pick's wait is over: choose now, without a new roll

    def on_frame(self, frame: Mapping[str, Any]) -> Choice | None:
        """Take in a frame and say what to send (None: let things run)."""
        if not self.knowledge.observe(frame) and int(frame["tick"]) != 0:
            return None  # a repeated frame (after a reconnect): nothing new to act on
        human = frame["human"]
        return self.decide(int(frame["tick"]), human.get("holding"), human.get("subtask"), frame.get("subtasks", []))

    def wanted(self, holding: str | None, current: str | None) -> str:
        kb = self.knowledge
        # Ties among equally good subtasks are broken at random (the simulated human's default),
        # keeping the one being pursued when it is among them.
        return choose_subtask(self.kitchen, kb.kb.values, holding, kb.partner_holding, current, self.rng)

    def _feasible(self, holding: str | None) -> list[str]:
        ok = feasible(self.kitchen, self.knowledge.kb.values, holding)
        return [name for name, good in zip(subtasks.SUBTASK_NAMES, ok, strict=True) if good]

    def decide(self, tick: int, holding: str | None, running: str | None, offered: Sequence[str]) -> Choice | None:
        if running is not None:
            if running == self.random_pick:
                keep = running in self._feasible(holding)
            else:
                keep = self.wanted(holding, running) == running
            if keep:
                return None
            self.random_pick = None
            return Choice("interrupt", HALT)
        self.random_pick = None
        if not offered or tick < self.idle_until:
            return None
        waited, self.waited = self.waited, False
        if self.epsilon and self.rng.random() < self.epsilon:
            return self._random_pick(holding, offered)
        if self.noise and not waited and self.rng.random() < self.noise:
            if self.rng.random() < 0.5:
                self.idle_until = tick + 1 + int(self.rng.integers(LATE_MAX))
                self.waited = True
                return None
            return self._random_pick(holding, offered)
        name = self.wanted(holding, None)
        return Choice("subtask", name if name in offered else offered[0])

    def _random_pick(self, holding: str | None, offered: Sequence[str]) -> Choice:
        options = [name for name in self._feasible(holding) if name in offered] or list(offered)
        name = options[int(self.rng.integers(len(options)))]
        self.random_pick = name
        return Choice("subtask", name)
