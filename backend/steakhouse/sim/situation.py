"""Scripted situations: a hand-made world state on a real layout, run tick by tick with every step
recorded, for the behaviour experiments (sim/behaviours.py).

The simulated human (GreedyHuman, the rules' fixed tie-break order: a scripted situation, not a
sample) acts on its own KB, which may be set stale in chosen variables (e.g. it believes the robot
holds nothing). The fov_aware planner models that KB as it is; the baseline models a fully
perceiving human, by design. Both planners run with the same per-tick seeded streams, so until
their first different choice two runs are identical and a difference comes from the human model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from steakhouse.agents.context import Kitchen, kitchen
from steakhouse.agents.human_model import GreedyHuman, HumanMind, choose_subtask
from steakhouse.agents.planners import HierarchicalPlanner
from steakhouse.agents.registry import make_policy
from steakhouse.domain.layout import Layout, Pos, resolve_layout
from steakhouse.domain.rules import Event, step
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import HUMAN, ROBOT, Action, AgentState, WorldState, initial_state
from steakhouse.perception.knowledge import KnowledgeBase, KnowledgeModel

Stale = tuple[tuple[str, str], ...]  # (KB variable kind, the value the human believes)
NOTHING: Stale = (("robot", "nothing"),)  # the human believes the robot's hands are empty


@dataclass(frozen=True)
class Setup:
    """A world state: both agents, station contents (None keeps the layout's initial), the tick."""

    layout: str
    human: AgentState
    robot: AgentState
    grills: tuple[int | None, ...] | None = None
    boards: tuple[int | None, ...] | None = None
    sinks: tuple[int | None, ...] | None = None
    stale: Stale = ()
    tick: int = 10

    def state(self, layout: Layout) -> WorldState:
        s0 = initial_state(layout)
        return replace(
            s0,
            tick=self.tick,
            agents=(self.human, self.robot),
            grills=self.grills if self.grills is not None else s0.grills,
            boards=self.boards if self.boards is not None else s0.boards,
            sinks=self.sinks if self.sinks is not None else s0.sinks,
        )


@dataclass
class Tick:
    state: WorldState  # before the step
    human_action: Action
    robot_action: Action
    human_subtask: str | None
    human_kb: KnowledgeBase  # the simulated human's KB before the step
    info: dict[str, Any]
    robot_seen: bool  # the robot inside the human's FOV in this state
    events: tuple[Event, ...] = ()  # of the step taken from this state


@dataclass
class Run:
    planner: str
    kitchen: Kitchen
    ticks: list[Tick] = field(default_factory=list)

    def human_knows(self, tick: Tick, kind: str, value: str) -> bool:
        return self.kitchen.knowledge.value(tick.human_kb, kind) == value


def with_stale(kb: KnowledgeBase, km: KnowledgeModel, stale: Stale) -> KnowledgeBase:
    values = list(kb.values)
    for kind, value in stale:
        values[next(i for i, v in enumerate(km.vars) if v.kind == kind)] = value
    return replace(kb, values=tuple(values))


def run_situation(setup: Setup, planner: str, *, seed: int, ticks: int, params: dict[str, Any] | None = None) -> Run:
    """`ticks` steps of the situation with `planner` (a HierarchicalPlanner name) and `seed`."""
    layout = resolve_layout(setup.layout)
    k = kitchen(layout)
    state = setup.state(layout)
    human = GreedyHuman(k, tie_break="fixed")
    mind = HumanMind(with_stale(k.knowledge.initial(state), k.knowledge, setup.stale), held=state.human.holding)
    policy = make_policy(planner, k, params or {})
    if not isinstance(policy, HierarchicalPlanner):
        raise ValueError(f"scripted situations need a planner with a human model, not {planner!r}")
    memory = policy.initial_memory(state)
    if policy.fov_aware:  # the robot models the human's KB as it is: stale in the same variables
        memory = replace(memory, kb=with_stale(memory.kb, policy.kitchen.knowledge, setup.stale))
    out = Run(planner, k)
    events: tuple[Event, ...] = ()
    for _ in range(ticks):
        h_action, mind = human.act(mind, state, make_rng(seed, "human", state.tick))
        decision = policy.decide(state, memory, events, make_rng(seed, "robot", state.tick))
        memory = decision.memory
        seen = k.knowledge.fov.visible(state.human.pos, state.human.facing, state.robot.pos)
        record = Tick(state, h_action, decision.action, mind.subtask, mind.kb, decision.info, seen)
        state, events = step(layout, state, (h_action, decision.action))
        record.events = events
        mind = human.observe(mind, state, events)
        out.ticks.append(record)
    return out


ScriptedRobot = Callable[[WorldState, int], Action]  # (state, tick index) -> the robot's action


def run_scripted(setup: Setup, robot: ScriptedRobot, *, seed: int, ticks: int) -> Run:
    """The situation with a scripted robot instead of a planner (what-if runs: would a choice pay?)."""
    layout = resolve_layout(setup.layout)
    k = kitchen(layout)
    state = setup.state(layout)
    human = GreedyHuman(k, tie_break="fixed")
    mind = HumanMind(with_stale(k.knowledge.initial(state), k.knowledge, setup.stale), held=state.human.holding)
    out = Run("scripted", k)
    for i in range(ticks):
        h_action, mind = human.act(mind, state, make_rng(seed, "human", state.tick))
        r_action = robot(state, i)
        seen = k.knowledge.fov.visible(state.human.pos, state.human.facing, state.robot.pos)
        record = Tick(state, h_action, r_action, mind.subtask, mind.kb, {}, seen)
        state, record.events = step(layout, state, (h_action, r_action))
        mind = human.observe(mind, state, record.events)
        out.ticks.append(record)
    return out


def kb_gap_total(r: Run) -> int:
    """KB-gap variable-ticks of the human over the run."""
    return sum(r.kitchen.knowledge.gap(t.human_kb, t.state) for t in r.ticks)


# --- what happened in a run ------------------------------------------------------------------------


def informed(r: Run, obj: str, until: int | None = None) -> int | None:
    """First tick index (before `until`) at which the human's KB says the robot holds `obj` while
    it does."""
    for i, t in enumerate(r.ticks[:until]):
        if t.state.robot.holding == obj and r.human_knows(t, "robot", obj):
            return i
    return None


def robot_event(r: Run, kind: str, obj: str) -> int | None:
    """Tick index of the robot's first `kind` event ("dispense", "load", ...) with `obj`."""
    for i, t in enumerate(r.ticks):
        if any(e.kind == kind and e.agent == ROBOT and e.obj == obj for e in t.events):
            return i
    return None


def human_fetched(r: Run, obj: str) -> bool:
    return any(e.kind == "dispense" and e.agent == HUMAN and e.obj == obj for t in r.ticks for e in t.events)


def seen_streak(r: Run, holding: str, until: int | None = None) -> int:
    """Most consecutive ticks (before `until`) the robot stood in the human's FOV holding `holding`."""
    best = cur = 0
    for t in r.ticks[:until]:
        cur = cur + 1 if t.robot_seen and t.state.robot.holding == holding else 0
        best = max(best, cur)
    return best


def robot_path(r: Run, until: int | None = None) -> list[Pos]:
    """The robot's positions, one per tick, from the first state to the state at `until`."""
    end = len(r.ticks) if until is None else until + 1
    return [t.state.robot.pos for t in r.ticks[:end]]


def misdirected(r: Run) -> int:
    """Ticks the human spent on a subtask it would not have chosen knowing the world."""
    k, n = r.kitchen, 0
    for t in r.ticks:
        s = t.state
        truth = choose_subtask(
            k, k.knowledge.statuses(s), s.human.holding, s.robot.holding or "nothing", t.human_subtask
        )
        n += truth != t.human_subtask
    return n


def first_divergence(a: Run, b: Run) -> int | None:
    """Index of the first tick where the two runs chose different robot actions."""
    for i, (x, y) in enumerate(zip(a.ticks, b.ticks, strict=False)):
        if x.robot_action != y.robot_action:
            return i
    return None
