"""Random exploration (Stage 1): trajectories τ = (a, a1 … an-1) of the robot with the modelled
human following a believed subtask, its KB updating through its FOV along the way."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import choose_subtask
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.domain import subtasks
from steakhouse.domain.rules import Event, step
from steakhouse.domain.state import HUMAN, ROBOT, Action, WorldState
from steakhouse.perception.knowledge import KnowledgeBase


@dataclass(frozen=True, slots=True)
class RolloutEnd:
    state: WorldState
    kb: KnowledgeBase
    subtask: str
    reward: float  # discounted rewards and step costs collected along τ
    discount: float  # γ^n, to discount V(s') at the end

    def __init__(self, state: WorldState, kb: KnowledgeBase, subtask: str, reward: float, discount: float) -> None:
        # Written out as AgentState's (domain/state.py): compiled, it runs as C.
        _set = object.__setattr__  # frozen
        _set(self, "state", state)
        _set(self, "kb", kb)
        _set(self, "subtask", subtask)
        _set(self, "reward", reward)
        _set(self, "discount", discount)

    def __reduce__(self) -> tuple[type[RolloutEnd], tuple[WorldState, KnowledgeBase, str, float, float]]:
        # Pickled by its constructor (a frozen class compiled by mypyc, see steakhouse/_native.py).
        return (RolloutEnd, (self.state, self.kb, self.subtask, self.reward, self.discount))


def event_reward(cfg: PlannerConfig, events: tuple[Event, ...]) -> float:
    r, total = cfg.rewards, 0.0
    for e in events:
        if e.kind == "deliver":
            total += r.deliver
        elif e.kind == "garnish":
            total += r.garnish
        elif e.kind == "plate_steak":
            total += r.plate_steak
        elif e.kind == "wash_done":
            total += r.wash_done
        elif e.kind == "chop_done":
            total += r.chop_done
        elif e.kind == "load":
            total += {"meat": r.load_meat, "onion": r.load_onion, "plate": r.load_plate}.get(e.obj or "", 0.0)
        elif e.kind == "pickup" and e.obj == "clean_plate":
            total += r.pickup_clean_plate
    return total


class _Node:
    """What a rollout step from (state, KB, modelled human subtask, robot plan, perfect_human)
    needs, all pure functions of that key: both agents' action plans (subtasks.action_plan,
    the robot's made when first needed) and, per pair of actions, the step's outcome (state after, KB after, the
    modelled human's subtask after, the step's reward less its cost, and the node of the state
    after, linked when a rollout first goes on from it). Rollouts that share a prefix (the same
    first steps in every round, or under every continuation) share it, and walk it along the
    links without hashing a state again."""

    __slots__ = ("after", "human", "robot")

    def __init__(self, human: subtasks.ActionPlan) -> None:
        self.human = human
        self.robot: subtasks.ActionPlan | None = None
        self.after: dict[tuple[Action, Action], _Edge] = {}


class _Edge:
    """One step's outcome from a node (see _Node); `node` is the node of the state after, None
    until a rollout goes on from there."""

    __slots__ = ("gain", "kb", "node", "state", "subtask")

    def __init__(self, state: WorldState, kb: KnowledgeBase, subtask: str, gain: float) -> None:
        self.state, self.kb, self.subtask, self.gain = state, kb, subtask, gain
        self.node: _Node | None = None


StepMemo = dict[tuple, _Node]
MEMO_LIMIT = 5_000  # nodes hold states and KBs (a decision makes a few hundred): keeps a worker small


def _node(
    kitchen: Kitchen,
    memo: StepMemo,
    state: WorldState,
    kb: KnowledgeBase,
    subtask: str,
    robot_plan: str,
    perfect_human: bool,
) -> _Node:
    key = (state, kb, subtask, robot_plan, perfect_human)
    node = memo.get(key)
    if node is None:
        if len(memo) >= MEMO_LIMIT:
            memo.clear()
        node = memo[key] = _Node(subtasks.action_plan(kitchen.layout, kitchen.paths, state, HUMAN, subtask))
    return node


def rollout(
    kitchen: Kitchen,
    cfg: PlannerConfig,
    state: WorldState,
    kb: KnowledgeBase,
    perfect_human: bool,
    subtask: str,
    actions: list[Action | None],
    robot_plan: str,
    rng: np.random.Generator,
    memo: StepMemo | None = None,
) -> RolloutEnd:
    """`actions[i]` is the robot's action at step i, or None for "the next step of robot_plan"
    (exploration mixes purposeful steps with random ones). `memo` (optional, kept by the caller)
    caches the deterministic part of each step; it never changes the result."""
    layout, paths = kitchen.layout, kitchen.paths
    memo = {} if memo is None else memo
    action_plan, draw = subtasks.action_plan, subtasks.draw_action
    gamma = cfg.gamma
    total, disc = 0.0, 1.0
    node = _node(kitchen, memo, state, kb, subtask, robot_plan, perfect_human) if actions else None
    last = len(actions) - 1
    for i, planned in enumerate(actions):
        assert node is not None
        # The robot's draws come first, then the human's (as subtasks.next_action for each).
        if planned is None:
            if node.robot is None:
                node.robot = action_plan(layout, paths, state, ROBOT, robot_plan)
            robot_action = draw(node.robot, rng)
        else:
            robot_action = planned
        human_action = draw(node.human, rng)
        pair = (human_action, robot_action)
        edge = node.after.get(pair)
        if edge is None:
            edge = node.after[pair] = _Edge(
                *_step(kitchen, cfg, state, kb, perfect_human, subtask, human_action, robot_action)
            )
        state, kb, subtask = edge.state, edge.kb, edge.subtask
        total += disc * edge.gain
        disc *= gamma
        if i < last:
            if edge.node is None:
                edge.node = _node(kitchen, memo, state, kb, subtask, robot_plan, perfect_human)
            node = edge.node
    return RolloutEnd(state, kb, subtask, total, disc)


def _step(
    kitchen: Kitchen,
    cfg: PlannerConfig,
    state: WorldState,
    kb: KnowledgeBase,
    perfect_human: bool,
    subtask: str,
    human_action: Action,
    robot_action: Action,
) -> tuple[WorldState, KnowledgeBase, str, float]:
    layout, km = kitchen.layout, kitchen.knowledge
    robot_var = len(km.vars) - 1
    after, events = step(layout, state, (human_action, robot_action))
    new_kb = km.perfect(after) if perfect_human else km.update(kb, after, events)
    gain = event_reward(cfg, events) - (cfg.step_cost if robot_action != Action.STAY else 0.0)
    holding = after.human.holding
    # The modelled human keeps its intended subtask until its hands change, the subtask ends,
    # or what it knows changes its greedy choice (this is how being seen changes its plan).
    done = subtasks.progress(layout, state, after, HUMAN, subtask, human_action, events) != subtasks.Progress.ACTIVE
    if done or holding != state.human.holding or not subtasks.can_start(subtask, holding):
        subtask = choose_subtask(kitchen, new_kb.values, holding, new_kb.values[robot_var], None)
    elif new_kb.values != kb.values:
        old = choose_subtask(kitchen, kb.values, holding, kb.values[robot_var], None)
        new = choose_subtask(kitchen, new_kb.values, holding, new_kb.values[robot_var], None)
        if new != old:
            subtask = new
    return after, new_kb, subtask, gain
