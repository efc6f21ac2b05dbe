"""The simulated human: the greedy, myopic model of the original study, acting on its own KB.

With empty hands, by tiers: keep chopping or washing if that was the current subtask; else gather
what is missing — meat if a grill is empty (per KB) and the robot is not holding meat, an onion
if a board is empty and the robot holds none, a plate if a sink is empty and the robot holds none;
else prepare at a station — chop an onion waiting on a board, wash a dirty plate in the sink; else
take the clean plate from the sink when a steak is on the grill; otherwise fetch a plate. Within
a tier the subtasks are equally valuable (each gathers a missing ingredient, or each prepares
one), and the human picks one of them at random with its seeded RNG (paper Sec. II; the facts
file: "random tie-break among equals"); it keeps the one it picked while that is still in the best
tier. `tie_break="fixed"` gives the fixed order above instead (scripted tests, reproducing older
runs). Holding something, it carries it where it goes (subtasks.CARRY), unless its KB says that
station is taken (or, with a clean plate, that no steak is on the grill), in which case it sets
the object down on the nearest counter rather than block the station. It walks shortest paths
with seeded random tie-breaks.

Interruptions (paper Sec. VII-A; the measures contract): `HumanMind.interrupted` is true on the
tick the human changes its subtask before finishing it — a station found taken, a carried object
to be set down, a KB update that made the subtask pointless. A subtask is finished when the
human's own step changed what it holds, or it interacted at its board or sink and nothing is left
to chop or wash there (per its KB, which its own work updates at once).

Departures from the facts file, each on purpose:
- Setting a carried object down on a counter when its station is known to be taken. The
  original's human stood in front of the station until it freed, which deadlocks two agents
  whenever a station has a single access tile; participants do the same by an interrupt.
- It chops any onion waiting on a board and washes any dirty plate in a sink, not only one it put
  there itself. In a shared kitchen the robot loads stations too, and a human that ignores them
  leaves work that only one agent may finish; the robot's model (belief, rollouts) uses the same
  rule, so the planners are not misled by it.
- The clean-plate rule needs a steak on the grill (and a clean plate), not "garnish, plate and
  steak all in progress": a clean plate is worth taking only when a steak will come to be plated;
  the garnish is fetched after the steak (subtasks.CARRY), so waiting for it first adds nothing.
- The KB tells a cooking grill from a ready one (the original tracked only "meat on the grill"):
  readiness is visible, and the planners' KB-gap measure should count a steak seen cooking and
  now ready as something the human does not know. The greedy rules themselves only ask whether a
  grill is empty, as the original did.
- The robot's model of this human uses the fixed order inside its rollouts (belief.py spreads
  its belief over the tied choices instead of sampling the tie-break); the abstract value
  averages over the tied choices of the human's next subtask (planners/abstract.py).

This is the environment-side human. The robot's *model* of the human (agents/belief.py) uses
the same rules and the same perception code, but is a separate object with its own KB estimate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.rules import Event
from steakhouse.domain.state import HUMAN, Action, WorldState
from steakhouse.perception.knowledge import KnowledgeBase, status_value

TIE_BREAKS = ("random", "fixed")


@dataclass(frozen=True, slots=True)
class HumanMind:
    kb: KnowledgeBase
    subtask: str | None = None
    interrupted: bool = False  # this tick's subtask replaced an unfinished one
    held: str | None = None  # what the human held when it last acted
    interacted: bool = False  # its last action was an interact


def choose_subtask(
    kitchen: Kitchen,
    kb_values: tuple[str, ...],
    holding: str | None,
    partner_holding: str,
    current: str | None,
    rng: np.random.Generator | None = None,
) -> str:
    """The greedy rule, given KB statuses (KnowledgeModel.vars order) and what the partner holds
    per that KB ("nothing" or an object). Ties within a tier: `current` if it is among them, else
    a draw from `rng`, else (rng None) the first in the fixed order."""
    return _pick(subtask_options(kitchen, kb_values, holding, partner_holding, current), current, rng)


def subtask_options(
    kitchen: Kitchen, kb_values: tuple[str, ...], holding: str | None, partner_holding: str, current: str | None
) -> tuple[str, ...]:
    """The equally valuable subtasks the greedy rule chooses among (the best non-empty tier), in
    the fixed order. Memoised per knowledge model: the planners ask it in their inner loops, and
    its inputs are a few short strings (the memo is bounded by the statuses a kitchen can have)."""
    key = (kb_values, holding, partner_holding, current)
    memo = kitchen.knowledge.options_memo
    found = memo.get(key)
    if found is None:
        if len(memo) >= _OPTIONS_LIMIT:
            memo.clear()
        found = memo[key] = tuple(_options(kitchen, kb_values, holding, partner_holding, current))
    return found


_OPTIONS_LIMIT = 100_000


def _options(
    kitchen: Kitchen, kb_values: tuple[str, ...], holding: str | None, partner_holding: str, current: str | None
) -> list[str]:
    status: dict[str, list[str]] = {"grill": [], "board": [], "sink": []}
    for var, value in zip(kitchen.knowledge.vars, kb_values, strict=True):
        if var.kind in status:
            status[var.kind].append(value)
    if holding is not None:
        # Carrying an ingredient or dirty plate to a station known to be taken: set it down on a
        # counter instead of standing in front of the station (what participants do by interrupt).
        station = _LOADS.get(holding)
        if station is not None and "empty" not in status[station]:
            return ["place_on_counter"]
        if holding == tiles.CLEAN_PLATE and all(v == "empty" for v in status["grill"]):
            return ["place_on_counter"]  # no steak coming: don't block the grill waiting for one
        return [subtasks.CARRY[holding]]
    boards_onion = any(v.startswith("onion") for v in status["board"])
    sinks_dirty = any(v.startswith("dirty") for v in status["sink"])
    if (current == "chop_onion" and boards_onion) or (current == "wash_plate" and sinks_dirty):
        return [current]
    gather = [
        name
        for name, ok in (
            ("pickup_meat", "empty" in status["grill"] and partner_holding != tiles.MEAT),
            ("pickup_onion", "empty" in status["board"] and partner_holding != tiles.ONION),
            ("pickup_plate", "empty" in status["sink"] and partner_holding != tiles.DIRTY_PLATE),
        )
        if ok
    ]
    prepare = [name for name, ok in (("chop_onion", boards_onion), ("wash_plate", sinks_dirty)) if ok]
    for tier in (gather, prepare):
        if tier:
            return tier
    steak_coming = any(v != "empty" for v in status["grill"])
    if "clean" in status["sink"] and steak_coming:
        return ["pickup_clean_plate"]
    return ["pickup_plate"]


def _pick(tier: tuple[str, ...], current: str | None, rng: np.random.Generator | None) -> str:
    if len(tier) == 1 or rng is None:
        return tier[0]
    if current in tier:
        return current  # keep the choice already made among equals: no dithering between ties
    return tier[int(rng.integers(len(tier)))]


_LOADS = {tiles.MEAT: "grill", tiles.ONION: "board", tiles.DIRTY_PLATE: "sink"}
# The station work that takes several interacts: (station kind, KB status prefix of work left).
_STATION_WORK = {"chop_onion": ("board", "onion"), "wash_plate": ("sink", "dirty")}


class GreedyHuman:
    """Environment-side simulated human. `perfect_perception` makes its KB equal the world;
    `tie_break` is "random" (seeded, the default) or "fixed" (the rules' order)."""

    def __init__(self, kitchen: Kitchen, perfect_perception: bool = False, tie_break: str = "random") -> None:
        if tie_break not in TIE_BREAKS:
            raise ValueError(f"tie_break must be one of {', '.join(TIE_BREAKS)}, got {tie_break!r}")
        self.kitchen = kitchen
        self.perfect = perfect_perception
        self.random_ties = tie_break == "random"
        self._robot_var = len(kitchen.knowledge.vars) - 1  # robot_holding is last
        # Several grills, boards or sinks: the human heads for the one its KB says suits the
        # subtask (a stale KB can send it to the wrong one: a redundant trip, then it sees).
        layout = kitchen.layout
        self._several = any(len(layout.positions(ch)) > 1 for ch in (tiles.GRILL, tiles.BOARD, tiles.SINK))

    def _believed(self, values: tuple[str, ...]) -> subtasks.Stations:
        """Station contents as the KB has them (its statuses read back as WorldState values)."""
        layout = self.kitchen.layout
        found: dict[str, list[int | None]] = {"grill": [], "board": [], "sink": []}
        done = {"grill": layout.cook_time, "board": layout.chop_time, "sink": layout.wash_time}
        for var, value in zip(self.kitchen.knowledge.vars, values, strict=True):
            if var.kind in found:
                found[var.kind].append(status_value(value, done[var.kind]))
        return tuple(found["grill"]), tuple(found["board"]), tuple(found["sink"])

    def initial(self, state: WorldState) -> HumanMind:
        return HumanMind(self.kitchen.knowledge.initial(state), held=state.human.holding)

    def choose(self, mind: HumanMind, state: WorldState, rng: np.random.Generator | None = None) -> str:
        values = mind.kb.values
        current = None if self.finished(mind, state) else mind.subtask
        return choose_subtask(
            self.kitchen,
            values,
            state.human.holding,
            values[self._robot_var],
            current,
            rng if self.random_ties else None,
        )

    def finished(self, mind: HumanMind, state: WorldState) -> bool:
        """Whether the human's own last step finished `mind.subtask`: its hands changed (every
        subtask but chopping and washing ends so), or it interacted at its board or sink and, as
        far as it knows, nothing is left to chop or wash there."""
        if mind.subtask is None:
            return False
        if state.human.holding != mind.held:
            return True
        if mind.subtask in _STATION_WORK and mind.interacted:
            kind, prefix = _STATION_WORK[mind.subtask]
            values = zip(self.kitchen.knowledge.vars, mind.kb.values, strict=True)
            return not any(var.kind == kind and value.startswith(prefix) for var, value in values)
        return False

    def act(self, mind: HumanMind, state: WorldState, rng: np.random.Generator) -> tuple[Action, HumanMind]:
        return self.pursue(mind, state, self.choose(mind, state, rng), rng)

    def pursue(
        self, mind: HumanMind, state: WorldState, name: str, rng: np.random.Generator
    ) -> tuple[Action, HumanMind]:
        """The next action of subtask `name` and the mind that pursues it (`act` after its choice;
        the other simulated humans, agents/humans/, choose otherwise and walk the same way)."""
        k = self.kitchen
        stations = self._believed(mind.kb.values) if self._several else None
        action = subtasks.next_action(k.layout, k.paths, state, HUMAN, name, rng, stations)
        interrupted = mind.subtask is not None and name != mind.subtask and not self.finished(mind, state)
        return action, replace(
            mind, subtask=name, interrupted=interrupted, held=state.human.holding, interacted=action == Action.INTERACT
        )

    def observe(self, mind: HumanMind, state: WorldState, events: tuple[Event, ...]) -> HumanMind:
        """Update the KB from the state after a step (and the human's own interactions)."""
        return replace(mind, kb=self.kitchen.knowledge.observe(mind.kb, state, events, perfect=self.perfect))
