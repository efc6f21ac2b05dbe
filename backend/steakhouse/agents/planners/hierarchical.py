"""The paper's hierarchical online planner (Sec. V), shared by `fov_aware`, `baseline` and the
extension `fov_aware_kbcost`.

Each decision:
  0. update the modelled human KB (FOV-aware: the same FOV and kb_delay rules as the human;
     baseline: equal to the world) and the belief over the human's subtask (agents/belief.py);
  1. for each robot action a of the 6, roll out `n_rollouts` seeded random trajectories of length
     `rollout_depth` under each believed subtask (rollout.py), the modelled human's KB updating
     through its FOV along the way;
  2-3. value each reached state s' by the look-ahead of abstract.py, which takes the KB reached
     at s' into account: the human's next subtask choice is made on that KB (a stale KB can
     cost a redundant trip), and only after it does the KB align with the world;
  4. Q(b, a) = Σ_s b(s) (R + γ Σ_s' T(s, a, s') V(s')), argmax with a seeded tie-break (the
     paper's Eq. 2 V: task costs and rewards only). The extension `kb_gap_cost` λ > 0 (planner
     `fov_aware_kbcost`) values V(s') - λ·gap(s') instead, gap(s') the modelled human's KB gap.

T(s, a, s') is the frequency of reaching s' over the sampled trajectories (Sec. V-A): with
`q_estimate = "mean"` Q(b, a) is the mean over the rounds of trajectories, i.e. the expectation
under those visit frequencies. Continuations a1..an-1: round 0 follows the robot's best subtask
from the abstract search, round 1 stays put (lingering in the human's view is how the robot
informs), later rounds explore (each step uniformly random with probability `explore`, else the
plan's next step). Rounds use common random numbers: one continuation and one random stream
shared by all six first actions, so Q differences come from the actions. The work is anytime:
rounds of (r, all actions) run until n_rollouts or the budget, and the answer uses the completed
rounds (the plan's next step if none finished).

Departures from the paper, each on purpose. Their effects are measured on the development split
only (`steakhouse experiment evaluate --split dev`, docs/results/evaluate-dev.md; the parameter
variants by `--param`); no figure is kept here, so none goes stale:
- `q_estimate = "max"` (the default) values an action by its best round instead of the mean:
  the robot chooses its own continuation, so the worth of a first action is that of the best way
  on from it that was tried; the mean charges an action for random continuation steps the robot
  would never take. The human's stochastic moves are still averaged (each round is one sample of
  them under common random numbers). `q_estimate = "mean"` is the paper's expectation.
- The rounds' continuations are not uniformly random: one follows the plan, one stays in place,
  the others mix the plan's steps with random ones (`explore`): a handful of trajectories must
  contain the useful ones (a wait in the human's view), which uniform sampling rarely finds.
- The robot follows its plan's next step unless another action's Q is higher by `plan_margin`:
  with a few samples, near-ties between actions are sampling noise, and following the plan keeps
  the robot purposeful.
- STAY has no step cost (every other robot action costs `step_cost`): waiting in the human's
  view is how the robot informs it, and a wait already pays for itself in lost time through the
  discounting of the task rewards.
- The abstract search is a greedy look-ahead over subtask completions with precomputed
  distances, not a bounded A* over a dense abstract MDP (abstract.py), so it needs no
  preparation and little memory.
- `stale_subtasks` k (default 1, the paper's abstraction: the KB aligns with the world once the
  human's next subtask is chosen) is an option: with k > 1 the modelled human makes its next k
  subtask choices in the look-ahead on its rolled-out KB, seeing only the stations it reaches
  (abstract.py), so a stale belief costs the redundant trips it causes, as task cost, never as
  the KB-gap measure. Its default is decided on the dev split (docs/results/stale-subtasks-dev.md).

An extension, not the paper's and never the default: `kb_gap_cost` λ (planner
`fov_aware_kbcost`, λ = 2) charges V(s') for each KB variable the modelled human has wrong at s'
(the baseline's modelled KB is the world: it never pays). The paper's V prices the KB only
through the human's next subtask, so a misperception the robot leaves behind (it shows the human
the onion it carries, then sets it down out of view) costs it nothing though the human acts on it
later. λ prices each such variable as one redundant trip's worth of time (λ = 2: about 10 steps
at `time_cost` 0.2), small against the task's rewards. It charges the robot with the very gap
function the KB-gap outcome measure uses, so a smaller KB gap under it is partly built in: report
it as the extension it is, beside the paper's planner (`evaluate --planner fov_aware_kbcost`,
docs/results/).

Cached across decisions (per planner, i.e. per kitchen and config): the path and FOV tables
(Kitchen), the abstract values (AbstractValuer.cache) and the rollout steps (rollout.StepMemo:
per state, KB and subtask, both agents' action plans and each action pair's outcome). Every
cache holds a pure function of its key, bounded in size, so a warm planner decides exactly as a
fresh one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from steakhouse.agents.base import Budget, Decision
from steakhouse.agents.belief import NAMES, prior
from steakhouse.agents.belief import feasible as feasible_subtasks
from steakhouse.agents.belief import update as update_belief
from steakhouse.agents.context import Kitchen
from steakhouse.agents.context import kitchen as build_kitchen
from steakhouse.agents.planners.abstract import AbstractValuer
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.agents.planners.rollout import RolloutEnd, StepMemo, rollout
from steakhouse.domain import subtasks
from steakhouse.domain.rules import Event
from steakhouse.domain.seeding import derived_rng
from steakhouse.domain.state import ACTIONS, ROBOT, Action, AgentState, WorldState
from steakhouse.perception.fov import FovConfig
from steakhouse.perception.knowledge import KnowledgeBase


@dataclass(frozen=True, slots=True)
class PlannerMemory:
    kb: KnowledgeBase  # the robot's model of the human's KB
    belief: tuple[float, ...]  # over belief.NAMES
    last_human: AgentState
    tick: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "kb": self.kb.state_dict(),
            "belief": list(self.belief),
            "last_human": self.last_human.to_dict(),
            "tick": self.tick,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PlannerMemory:
        return cls(
            KnowledgeBase.from_state_dict(d["kb"]),
            tuple(d["belief"]),
            AgentState.from_dict(d["last_human"]),
            int(d["tick"]),
        )


class HierarchicalPlanner:
    def __init__(self, kitchen: Kitchen, cfg: PlannerConfig, *, fov_aware: bool, name: str | None = None) -> None:
        self.name = name or ("fov_aware" if fov_aware else "baseline")
        self.cfg = cfg
        self.fov_aware = fov_aware
        # The robot's model of the human perceives with the configured FOV and delay.
        self.kitchen = (
            build_kitchen(kitchen.layout, FovConfig(degrees=cfg.fov_degrees), cfg.kb_delay) if fov_aware else kitchen
        )
        self.valuer = AbstractValuer(self.kitchen, cfg)
        self._robot_var = len(self.kitchen.knowledge.vars) - 1
        self._steps: StepMemo = {}  # rollout steps, a pure function of their key (rollout.py)

    def __reduce__(self) -> tuple[Any, tuple[Kitchen, PlannerConfig, bool, str]]:
        # Pickled (and deep-copied) by its constructor: the memos are pure functions of their keys
        # and start empty (the compiled rollout nodes in them do not pickle). The model's own
        # kitchen rebuilds the same model kitchen.
        return (_planner, (self.kitchen, self.cfg, self.fov_aware, self.name))

    # -- memory --------------------------------------------------------------------------------
    def initial_memory(self, state: WorldState) -> PlannerMemory:
        km = self.kitchen.knowledge
        kb = km.initial(state)
        ok = feasible_subtasks(self.kitchen, kb.values, state.human.holding)
        return PlannerMemory(kb, tuple(prior(ok, self.cfg.belief_floor)), state.human, state.tick)

    def observe(self, memory: PlannerMemory, state: WorldState, events: tuple[Event, ...]) -> PlannerMemory:
        km = self.kitchen.knowledge
        if state.tick == memory.tick:  # first decision of the episode: nothing new to see yet
            return memory
        kb = km.update(memory.kb, state, events) if self.fov_aware else km.perfect(state)
        belief = update_belief(
            self.kitchen,
            np.asarray(memory.belief),
            kb.values,
            memory.last_human,
            state,
            prior_mix=self.cfg.belief_prior_mix,
            floor=self.cfg.belief_floor,
        )
        return PlannerMemory(kb, tuple(belief.tolist()), state.human, state.tick)

    # -- decision ------------------------------------------------------------------------------
    def decide(
        self,
        state: WorldState,
        memory: PlannerMemory,
        events: tuple[Event, ...],
        rng: np.random.Generator,
        budget: Budget | None = None,
    ) -> Decision:
        cfg, k = self.cfg, self.kitchen
        memory = self.observe(memory, state, events)
        belief = np.asarray(memory.belief)
        believed = self._believed(belief)
        seconds = self._seconds(budget)
        over = Budget(seconds, budget.clock if budget else None).deadline()
        n_rounds = min(cfg.n_rollouts, budget.max_rollouts) if budget and budget.max_rollouts else cfg.n_rollouts
        hits0, evals0 = self.valuer.hits, self.valuer.evals
        stale = self.fov_aware and cfg.stale_subtasks > 1  # the baseline's modelled KB is the world
        rounds = 0
        plan = self.valuer.plan(state, believed[0][0])
        q = np.full(len(ACTIONS), -np.inf)
        q_sum = np.zeros(len(ACTIONS))
        # A budget already spent (the request reached us late) skips straight to the fallback.
        budget_hit = over()
        for r in range(0 if budget_hit else n_rounds):
            cont = self._continuation(r, rng)
            # One stream per round, restarted for every trajectory (common random numbers);
            # restoring its start state is the same stream as a new generator from the seed.
            shared = derived_rng(int(rng.integers(2**32)))
            start = shared.bit_generator.state
            round_q = np.zeros(len(ACTIONS))
            for ai, first in enumerate(ACTIONS):
                for name, weight in believed:
                    shared.bit_generator.state = start
                    end = rollout(
                        k, cfg, state, memory.kb, not self.fov_aware, name, [first, *cont], plan, shared, self._steps
                    )
                    then = self._next_choice(end) if self.fov_aware else None
                    v = self.valuer.value(end.state, end.subtask, then, end.kb.values if stale else None)
                    if cfg.kb_gap_cost:
                        v -= cfg.kb_gap_cost * k.knowledge.gap(end.kb, end.state)
                    round_q[ai] += weight * (end.reward + end.discount * v)
            if cfg.q_estimate == "max":
                q = np.maximum(q, round_q)  # the robot picks its continuation: its best round
            else:
                q_sum += round_q  # the expectation over the sampled trajectories
            rounds += 1
            if over():
                budget_hit = rounds < n_rounds
                break
        if rounds and cfg.q_estimate == "mean":
            q = q_sum / rounds
        plan_action = subtasks.next_action(k.layout, k.paths, state, ROBOT, plan, rng)
        if rounds:
            # Deviate from the plan's own next step only for a clear gain: near-ties between
            # actions are sampling noise, and following the plan keeps the robot purposeful.
            if q[plan_action] >= q.max() - cfg.plan_margin:
                action = plan_action
            else:
                best = np.flatnonzero(q >= q.max() - 1e-9)
                action = ACTIONS[int(best[rng.integers(len(best))]) if len(best) > 1 else int(best[0])]
        else:  # no round finished inside the budget: the next step of the robot's plan
            action = plan_action
        info = {
            "belief": {NAMES[i]: round(float(p), 4) for i, p in enumerate(belief) if p >= 0.05},
            "believed": [n for n, _ in believed],
            # No round inside the budget leaves q at -inf: say nothing rather than store a
            # non-finite number (JSON has none; PostgreSQL's JSONB refuses it).
            "q": {a.label: round(float(v), 3) for a, v in zip(ACTIONS, q, strict=True)} if rounds else {},
            "rounds": rounds,
            "rollouts": rounds * len(ACTIONS) * len(believed),
            "abstract_evals": self.valuer.evals - evals0,
            "cache_hits": self.valuer.hits - hits0,
            "budget_hit": budget_hit,
            "robot_plan": plan,
            "model_kb_gap": self.kitchen.knowledge.gap(memory.kb, state),
        }
        return Decision(action, memory, info)

    def _continuation(self, r: int, rng: np.random.Generator) -> list[Action | None]:
        """Round r's continuation a1..an-1 (None = the next step of the plan). Round 0 follows the
        plan, round 1 holds still (lingering where the human can see the robot), later rounds
        explore: each step random with probability `explore`, else the plan's next step."""
        n = self.cfg.rollout_depth - 1
        if r == 0:
            return [None] * n
        if r == 1:
            return [Action.STAY] * n
        draws = rng.integers(len(ACTIONS), size=n)
        random_step = rng.random(n) < self.cfg.explore
        return [ACTIONS[i] if rand else None for i, rand in zip(draws, random_step, strict=True)]

    def _seconds(self, budget: Budget | None) -> float | None:
        """The one place the decision's time budget is decided: the configured `budget_ms` (a
        study's planner parameter), cut to the caller's `Budget.seconds` when the caller gives
        one (the time left before its deadline); None for no limit."""
        limits = [self.cfg.budget_ms / 1000] if self.cfg.budget_ms else []
        if budget is not None and budget.seconds is not None:
            limits.append(budget.seconds)
        return min(limits) if limits else None

    def _next_choice(self, end: RolloutEnd) -> tuple[str, ...] | None:
        """The modelled human's next free choice (its tied options) on the KB it has at the
        rollout's end."""
        return self.valuer.next_choice(end.kb.values, end.state.human.holding, end.subtask)

    def _believed(self, belief: np.ndarray) -> list[tuple[str, float]]:
        idx = [i for i in np.argsort(-belief) if belief[i] >= self.cfg.belief_threshold]
        if not idx:
            idx = [int(np.argmax(belief))]
        total = float(belief[idx].sum())
        return [(NAMES[i], float(belief[i]) / total) for i in idx]


def _planner(kitchen: Kitchen, cfg: PlannerConfig, fov_aware: bool, name: str) -> HierarchicalPlanner:
    """HierarchicalPlanner.__reduce__'s constructor (its keyword arguments by position)."""
    return HierarchicalPlanner(kitchen, cfg, fov_aware=fov_aware, name=name)
