"""Abstract states and their heuristic value (Stages 2-3 of the paper's planner).

A reached state s' is reduced to an abstract state: station statuses, orders left, what each
agent holds, and the human's current subtask; the human's KB is assumed to align with the world
from then on. Its value is a look-ahead over subtask completions: each agent in turn completes a
subtask (the human: its current one first, then the greedy rule with full knowledge; the robot:
the best first subtask found by trying each feasible one, then the greedy rule). The cost of a
step is the fewest timesteps for the agent doing it (precomputed distances) and progress earns
the configured rewards, discounted per timestep:

    V(s') = Σ_k (γ^{t_k} R_k - c · C_k),   t_k = time the k-th subtask completes, C_k its cost,

over the completions within `abstract_horizon` timesteps (at most `abstract_depth` of them); a
fixed time window keeps values comparable between states (a window of k completions would make
a state that spends one on setting a plate down look better).

A human subtask made redundant by a stale KB (fetching meat for a grill the robot has filled)
costs its trip and ends with the object set on a counter: that is where informing the human pays.
Positions enter only through the first leg of each agent, so the value is cached by the abstract
state plus both positions; the cache lives as long as the planner (one per kitchen and config).
"""

from __future__ import annotations

from dataclasses import dataclass

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import choose_subtask
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import NEIGHBOURS, Pos
from steakhouse.domain.state import HUMAN, ROBOT, START_FACING, AgentState, WorldState
from steakhouse.perception.knowledge import board_status, grill_status, sink_status

CACHE_LIMIT = 200_000


@dataclass(slots=True)
class _Agent:
    pos: Pos
    holding: str | None
    subtask: str | None
    free_at: int


class AbstractValuer:
    def __init__(self, kitchen: Kitchen, cfg: PlannerConfig) -> None:
        self.k, self.cfg = kitchen, cfg
        layout = kitchen.layout
        self.access: dict[Pos, Pos] = {}
        for t in kitchen.paths.targets:
            for dx, dy in NEIGHBOURS:
                p = (t[0] + dx, t[1] + dy)
                if layout.walkable(p):
                    self.access[t] = p
                    break
        # Index of each grill, board and sink among its kind (the state's tuples use it).
        self.slot: dict[Pos, int] = {
            p: i for ch in (tiles.GRILL, tiles.BOARD, tiles.SINK) for i, p in enumerate(layout.positions(ch))
        }
        self.cache: dict[tuple, float] = {}
        self.plans: dict[tuple, str] = {}
        self._legs: dict[tuple, tuple[Pos, int] | bool | None] = {}
        self.hits = 0
        self.evals = 0
        r = cfg.rewards
        self.reward = {
            "deliver_dish": r.deliver,
            "pickup_garnish": r.garnish,
            "pickup_steak": r.plate_steak,
            "wash_plate": r.wash_done,
            "chop_onion": r.chop_done,
            "place_meat": r.load_meat,
            "place_onion": r.load_onion,
            "place_plate": r.load_plate,
            "pickup_clean_plate": r.pickup_clean_plate,
        }

    def value(self, state: WorldState, human_subtask: str | None) -> float:
        h, r = state.agents
        key = (state.grills, state.boards, state.sinks, state.delivered, h.pos, h.holding, r.pos, r.holding, human_subtask)
        found = self.cache.get(key)
        if found is not None:
            self.hits += 1
            return found
        self.evals += 1
        best, plan = self._search(state, human_subtask)
        if len(self.cache) >= CACHE_LIMIT:
            self.cache.clear()
            self.plans.clear()
        self.cache[key] = best
        self.plans[key] = plan
        return best

    def plan(self, state: WorldState, human_subtask: str | None) -> str:
        """The robot's best first subtask from this state (what its rollouts head for)."""
        h, r = state.agents
        key = (state.grills, state.boards, state.sinks, state.delivered, h.pos, h.holding, r.pos, r.holding, human_subtask)
        if key not in self.plans:
            self.value(state, human_subtask)
        return self.plans[key]

    def _search(self, state: WorldState, human_subtask: str | None) -> tuple[float, str]:
        r = state.robot
        statuses = self._statuses(state.grills, state.boards, state.sinks)
        candidates = [c for c in subtasks.available(r.holding) if self._sensible(c, statuses)]
        scored = [(self._simulate(state, human_subtask, c), c) for c in candidates]
        return max(scored) if scored else (0.0, "place_on_counter")

    # -- the look-ahead -------------------------------------------------------------------------
    def _statuses(self, grills: list | tuple, boards: list | tuple, sinks: list | tuple) -> tuple[str, ...]:
        lay = self.k.layout
        out = [grill_status(g, lay.cook_time) for g in grills]
        out += [board_status(b, lay.chop_time) for b in boards]
        out += [sink_status(s, lay.wash_time) for s in sinks]
        return tuple(out)

    def _unblock(self, statuses: tuple[str, ...], holding: str | None, partner: str | None) -> str | None:
        """The robot serves what the partner is waiting for first: an onion for a partner holding a
        plated steak, meat for one holding a clean plate (the greedy rule alone would fetch meat
        while the partner waits for garnish)."""
        if holding is not None:
            return None
        n_g = len(self.k.layout.positions(tiles.GRILL))
        n_b = len(self.k.layout.positions(tiles.BOARD))
        grills, boards = statuses[:n_g], statuses[n_g : n_g + n_b]
        if partner == tiles.STEAK_PLATE and all(b == "empty" for b in boards):
            return "pickup_onion"
        if partner == tiles.STEAK_PLATE and any(b.startswith("onion") for b in boards):
            return "chop_onion"
        if partner == tiles.CLEAN_PLATE and all(g == "empty" for g in grills):
            return "pickup_meat"
        return None

    def _sensible(self, name: str, statuses: tuple[str, ...]) -> bool:
        if name == "chop_onion":
            return any(s.startswith("onion") for s in statuses)
        if name == "wash_plate":
            return any(s.startswith("dirty") for s in statuses)
        if name == "pickup_clean_plate":
            return "clean" in statuses
        return True

    def _simulate(self, state: WorldState, human_subtask: str | None, robot_first: str) -> float:
        k, cfg, lay = self.k, self.cfg, self.k.layout
        h, r = state.agents
        agents = [_Agent(h.pos, h.holding, human_subtask, 0), _Agent(r.pos, r.holding, robot_first, 0)]
        # Grill contents as absolute ready times; boards and sinks as counts.
        ready: list[int | None] = [None if g is None else max(0, lay.cook_time - g) for g in state.grills]
        boards, sinks = list(state.boards), list(state.sinks)
        delivered, orders = state.delivered, state.orders
        gamma, value, horizon = cfg.gamma, 0.0, cfg.abstract_horizon
        completed, guard = 0, 0
        while completed < cfg.abstract_depth and delivered < orders and guard < 4 * cfg.abstract_depth:
            guard += 1
            who = HUMAN if agents[HUMAN].free_at <= agents[ROBOT].free_at else ROBOT
            a, other = agents[who], agents[1 - who]
            t = a.free_at
            if t >= horizon:
                break
            grills_now = [None if x is None else lay.cook_time - max(0, x - t) for x in ready]
            if a.subtask is not None and subtasks.can_start(a.subtask, a.holding):
                name = a.subtask
            else:
                statuses = (*self._statuses(grills_now, boards, sinks), other.holding or "nothing")
                name = choose_subtask(k, statuses, a.holding, other.holding or "nothing", None)
                if who == ROBOT:
                    name = self._unblock(statuses, a.holding, other.holding) or name
            a.subtask = None
            leg = self._leg(a.pos, name)
            if leg is None:
                a.free_at = t + 1
                continue
            target, dist = leg
            arrive = t + dist + 1
            a.pos = self.access.get(target, a.pos)
            gain, arrive = self._apply(name, a, arrive, target, ready, boards, sinks)
            if gain is None:
                # Nothing to do there yet (a steak not on the grill, garnish not chopped): wait in
                # place until the partner's next completion, then try again.
                a.subtask = name
                a.free_at = max(arrive, other.free_at + 1)
                continue
            if name == "deliver_dish":
                delivered += 1
            # The paper's V = -C + R - C + R ...: costs in timesteps, rewards discounted by time.
            # Every state is judged over the same time window, so doing less never looks better.
            if arrive <= horizon:
                value += gain * gamma**arrive
            value -= cfg.time_cost * (min(arrive, horizon) - t)
            a.free_at = arrive
            completed += 1
        return value

    def _leg(self, pos: Pos, name: str) -> tuple[Pos, int] | None:
        """Nearest station of the subtask's kind from pos and the steps to it (cached: positions
        and stations are few). Setting down is priced at the nearest counter, free or not: the
        value must depend only on its cache key, never on what earlier calls saw."""
        station = subtasks.SPECS[name].station
        key = (pos, station)
        found = self._legs.get(key, False)
        if found is False:
            candidates = tuple(p for p in self.k.layout.positions(station) if p in self.k.paths.index)
            target = self.k.paths.nearest(_as_agent(pos), candidates)
            found = None if target is None else (target, self.k.paths.distance_from(pos, target))
            if len(self._legs) >= CACHE_LIMIT:
                self._legs.clear()
            self._legs[key] = found
        return found

    def _apply(
        self, name: str, a: _Agent, arrive: int, target: Pos, ready: list[int | None], boards: list, sinks: list
    ) -> tuple[float | None, int]:
        """Effects of completing `name` at time `arrive`: (reward, completion time), or
        (None, arrive) when the agent can only wait for the partner."""
        lay = self.k.layout
        gain = self.reward.get(name, 0.0)
        spec = subtasks.SPECS[name]
        i = self.slot.get(target, -1)
        if name in ("pickup_meat", "pickup_onion", "pickup_plate"):
            a.holding = spec.gives
            return 0.0, arrive
        if name == "place_on_counter":
            a.holding = None
            return 0.0, arrive
        if name in ("place_meat", "place_onion", "place_plate"):
            slots = {"place_meat": ready, "place_onion": boards, "place_plate": sinks}[name]
            if slots[i] is not None:
                return self._to_counter(a, arrive)
            # A grill holds its ready time; a board or sink counts chops / rinses from 0.
            slots[i] = arrive + lay.cook_time if name == "place_meat" else 0
            a.holding = None
            return gain, arrive
        if name in ("chop_onion", "wash_plate"):
            slots, needed = (boards, lay.chop_time) if name == "chop_onion" else (sinks, lay.wash_time)
            if slots[i] is None or slots[i] >= needed:
                return 0.0, arrive
            done = arrive + needed - slots[i] - 1  # one interact per remaining chop / rinse
            slots[i] = needed
            return gain, done
        if name == "pickup_clean_plate":
            if sinks[i] is not None and sinks[i] >= lay.wash_time:
                sinks[i], a.holding = None, tiles.CLEAN_PLATE
                return gain, arrive
            return 0.0, arrive
        if name == "pickup_steak":
            if ready[i] is not None:
                done = max(arrive, ready[i])  # wait at the grill for the steak
                ready[i], a.holding = None, tiles.STEAK_PLATE
                return gain, done
            return None, arrive
        if name == "pickup_garnish":
            if boards[i] is not None and boards[i] >= lay.chop_time:
                boards[i], a.holding = None, tiles.DISH
                return gain, arrive
            return None, arrive
        if name == "deliver_dish":
            a.holding = None
            return gain, arrive
        return 0.0, arrive

    def _to_counter(self, a: _Agent, arrive: int) -> tuple[float, int]:
        # The station is taken: the trip was wasted and the object goes on a nearby counter.
        a.holding = None
        return 0.0, arrive + 2


def _as_agent(pos: Pos) -> AgentState:
    return AgentState(pos, START_FACING)
