"""A scripted participant's choices, from the masked frames alone (pure, seeded).

The bot remembers the last state it saw of each grill, board and sink (a frame shows stations
only inside the FOV) and follows the greedy rule of the simulated human: keep chopping or
washing; fetch meat for an empty grill, an onion for an empty board, a plate for an empty sink;
chop, wash, take a clean plate. Holding something, it carries it where it goes, or sets it down
on a counter when it remembers every such station busy. It sometimes interrupts with a direct
action (`interrupt_rate`), and interrupts when it has stood still too long, which unsticks it
when its subtask cannot finish (e.g. no free counter).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any

ACTIONS = ("up", "down", "left", "right", "stay", "interact")
_LOADS = {"meat": "grill", "onion": "board", "plate": "sink"}
STALL_FRAMES = 20


@dataclass
class BotChoice:
    kind: str  # "subtask" | "interrupt"
    value: str

    def message(self) -> dict[str, str]:
        if self.kind == "subtask":
            return {"type": "subtask", "name": self.value}
        return {"type": "interrupt", "action": self.value}


@dataclass
class BotPolicy:
    seed: int = 0
    interrupt_rate: float = 0.02
    stations: dict[tuple[int, int], tuple[str, str]] = field(default_factory=dict)  # pos -> (kind, status)
    _last_pose: Any = None
    _still: int = 0
    _current: str | None = None

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)

    def observe(self, frame: dict[str, Any]) -> None:
        for tile in frame.get("visible", []):
            station = tile.get("station")
            if station:
                self.stations[(tile["pos"][0], tile["pos"][1])] = (station["kind"], station["status"])

    def _statuses(self, kind: str) -> list[str]:
        return [status for k, status in self.stations.values() if k == kind]

    def choose(self, frame: dict[str, Any]) -> BotChoice | None:
        """What to send after this frame (None: let the current subtask run)."""
        self.observe(frame)
        human = frame["human"]
        pose = (tuple(human["pos"]), tuple(human["facing"]), human["holding"])
        self._still = self._still + 1 if pose == self._last_pose else 0
        self._last_pose = pose
        if self._still >= STALL_FRAMES:
            self._still = 0
            return BotChoice("interrupt", self.rng.choice(ACTIONS[:4]))
        if self.interrupt_rate and self.rng.random() < self.interrupt_rate:
            return BotChoice("interrupt", self.rng.choice(ACTIONS))
        if human.get("subtask"):
            self._current = human["subtask"]
            return None
        name = self.pick(human.get("holding"), list(frame.get("subtasks", [])))
        self._current = name
        return BotChoice("subtask", name) if name else None

    def pick(self, holding: str | None, offered: list[str]) -> str | None:
        if not offered:
            return None
        if holding is not None:
            station = _LOADS.get(holding)
            statuses = self._statuses(station) if station else []
            if statuses and "empty" not in statuses and "place_on_counter" in offered:
                return "place_on_counter"
            return offered[0]  # the carry subtask for what it holds
        boards, sinks, grills = self._statuses("board"), self._statuses("sink"), self._statuses("grill")
        wanted: list[str] = []
        if self._current == "chop_onion" and "onion" in boards:
            wanted.append("chop_onion")
        if self._current == "wash_plate" and "dirty" in sinks:
            wanted.append("wash_plate")
        if not grills or "empty" in grills:
            wanted.append("pickup_meat")
        if not boards or "empty" in boards:
            wanted.append("pickup_onion")
        if not sinks or "empty" in sinks:
            wanted.append("pickup_plate")
        if "onion" in boards:
            wanted.append("chop_onion")
        if "dirty" in sinks:
            wanted.append("wash_plate")
        if "clean" in sinks:
            wanted.append("pickup_clean_plate")
        wanted.append("pickup_plate")
        for name in wanted:
            if name in offered:
                return name
        return offered[0]


def questionnaire_answers(items: list[dict[str, Any]], rng: random.Random) -> dict[str, Any]:
    """Valid answers to the trial's items: a scale point on the step grid, a short text."""
    answers: dict[str, Any] = {}
    for item in items:
        if item.get("kind") == "text":
            if item.get("required"):
                answers[item["id"]] = "scripted participant"[: int(item.get("max_length", 1000))]
            continue
        lo, hi, step = int(item["min"]), int(item["max"]), int(item.get("step", 1))
        answers[item["id"]] = lo + step * rng.randint(0, (hi - lo) // step)
    return answers
