"""Abstract states and their heuristic value (Stages 2-3 of the paper's planner).

A reached state s' is reduced to an abstract state: station statuses, orders left, what each
agent holds, the human's current subtask, and the subtask the human will choose next on the KB it
has at s' (`human_next`, see `next_choice`). Its value is a look-ahead over subtask completions:
each agent in turn completes a subtask (the human: its current one, then — once its hands are
empty again — `human_next`, then the greedy rule with full knowledge; the robot: the best first
subtask found by trying each feasible one, then the greedy rule). The cost of a step is the fewest
timesteps for the agent doing it (precomputed distances) and progress earns the configured
rewards, discounted per timestep:

    V(s') = Σ_k (γ^{t_k} R_k - c · C_k),   t_k = time the k-th subtask completes, C_k its cost,

over the completions within `abstract_horizon` timesteps (at most `abstract_depth` of them); a
fixed time window keeps values comparable between states (a window of k completions would make
a state that spends one on setting a plate down look better).

The KB enters as in the paper (Sec. V-A/B: each rolled-out state is abstracted "with a KB not
seen before"; the KB aligns with the world once the human's subtask is known) and as in the
original code (the human's new subtask after completing the old one is chosen with the KB): the
human's next free choice is the greedy rule on the rolled-out KB, updated only by what the human
itself does on the way (its own loads, chops and pickups), and the value is the mean over the
rule's equally valuable options (the human picks among them at random); after that choice the KB
is taken to match the world. A choice made on a stale KB can be a redundant trip (meat for a grill the robot
has filled, a plate while the robot carries one), which costs its path and ends with the object
set on a counter: that is where having informed the human pays, and where a robot that shows the
human what it did gains in its own value. The baseline's modelled human perceives everything, so
its `human_next` is None and its values are those of the world (it picks, on the world, by
the rule's fixed order).

With `stale_subtasks` k > 1 (an option; k = 1 is the above, the paper's) the human's next k
empty-handed choices, and its carries between them, are made on its rolled-out KB (the greedy
rule's first option after the first choice, as in the world); the KB of a station becomes the
world's only when the human reaches that station in the look-ahead (the FOV model's sure case: it
faces what it works at; what it would glimpse on the way is not modelled), and an errand that
finds nothing to do there (no steak, nothing chopped) is chosen again with what it saw. So a
stale belief costs what it causes (a wasted trip, an object set on a counter) as task cost, never
through the KB-gap measure. The value's key then holds the rolled-out KB.

Positions enter only through the first leg of each agent, so the value is cached by the abstract
state plus both positions; the KB enters the key only through `human_next` (a few subtask names,
not the whole KB). The cache lives as long as the planner (one per kitchen and config).
"""

from __future__ import annotations

from dataclasses import dataclass

from steakhouse.agents.context import Kitchen
from steakhouse.agents.human_model import choose_subtask, subtask_options
from steakhouse.agents.planners.config import PlannerConfig
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import NEIGHBOURS, Pos
from steakhouse.domain.state import HUMAN, ROBOT, START_FACING, AgentState, WorldState
from steakhouse.perception.knowledge import board_status, grill_status, sink_status

CACHE_LIMIT = 200_000


def _key(
    state: WorldState,
    human_subtask: str | None,
    human_next: tuple[str, ...] | None,
    human_kb: tuple[str, ...] | None = None,
) -> tuple:
    """What an abstract value depends on (and nothing else: a cached value never depends on history)."""
    h, r = state.agents
    return (
        state.grills,
        state.boards,
        state.sinks,
        state.delivered,
        h.pos,
        h.holding,
        r.pos,
        r.holding,
        human_subtask,
        human_kb,
        human_next,
    )


@dataclass(slots=True)
class _Agent:
    pos: Pos
    holding: str | None
    subtask: str | None
    free_at: int
    then: str | None = None  # the next empty-handed choice, made on the KB (human only)
    kb: list[str] | None = None  # the human's stale KB while it still chooses on it (stale_subtasks > 1)
    stale: int = 0  # empty-handed choices after `then` still made on `kb`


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
        # Each station's KB variable, and its kind (what the human sees when it reaches it).
        self.var_of: dict[Pos, int] = {v.pos: i for i, v in enumerate(kitchen.knowledge.vars) if v.pos is not None}
        self.kind_of: dict[Pos, str] = {v.pos: v.kind for v in kitchen.knowledge.vars if v.pos is not None}
        self.cache: dict[tuple, float] = {}
        self.plans: dict[tuple, str] = {}
        self._legs: dict[tuple, tuple[Pos, int] | None] = {}
        self._status_memo: dict[tuple, tuple[str, ...]] = {}
        self._choices: dict[tuple, str] = {}
        self._cook, self._chop, self._wash = layout.cook_time, layout.chop_time, layout.wash_time
        self._next_memo: dict[tuple, tuple[str, ...] | None] = {}
        # γ^t for every t in the look-ahead window (the same floats as gamma ** t).
        self._pows = [cfg.gamma**t for t in range(cfg.abstract_horizon + 1)]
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

    def __reduce__(self) -> tuple[type[AbstractValuer], tuple[Kitchen, PlannerConfig]]:
        # Pickled (and deep-copied) by its constructor (a class compiled by mypyc, see
        # steakhouse/_native.py); the caches start empty: they hold pure functions of their keys.
        return (AbstractValuer, (self.k, self.cfg))

    def value(
        self,
        state: WorldState,
        human_subtask: str | None,
        human_next: tuple[str, ...] | None = None,
        human_kb: tuple[str, ...] | None = None,
    ) -> float:
        """V(s'); `human_kb` (the human's rolled-out KB) only with stale_subtasks > 1: its later
        choices are made on it too (see the module docstring)."""
        key = _key(state, human_subtask, human_next, human_kb)
        found = self.cache.get(key)
        if found is not None:
            self.hits += 1
            return found
        self.evals += 1
        best, plan = self._search(state, human_subtask, human_next, human_kb)
        if len(self.cache) >= CACHE_LIMIT:
            self.cache.clear()
            self.plans.clear()
        self.cache[key] = best
        self.plans[key] = plan
        return best

    def plan(self, state: WorldState, human_subtask: str | None) -> str:
        """The robot's best first subtask from this state (what its rollouts head for)."""
        key = _key(state, human_subtask, None)
        if key not in self.plans:
            self.value(state, human_subtask)
        return self.plans[key]

    def next_choice(
        self, kb_values: tuple[str, ...], holding: str | None, subtask: str | None
    ) -> tuple[str, ...] | None:
        """The subtasks the human may choose next with empty hands (the greedy rule's tied
        options), on its KB: the KB at the rollout's end, changed only by the human's own work on
        the way (finishing `subtask`, then carrying what it holds where it goes, per that KB).
        None if no chain of its subtasks gets its hands empty (every carry chain ends within
        four; the loop bound is a guard). Memoised: a pure function of its arguments."""
        key, memo = (kb_values, holding, subtask), self._next_memo
        if key in memo:
            return memo[key]
        if len(memo) >= CACHE_LIMIT:
            memo.clear()
        found = memo[key] = self._next_choice(kb_values, holding, subtask)
        return found

    def _next_choice(
        self, kb_values: tuple[str, ...], holding: str | None, subtask: str | None
    ) -> tuple[str, ...] | None:
        k = self.k
        values = list(kb_values)
        name = subtask
        for _ in range(6):
            if name is not None and subtasks.can_start(name, holding):
                holding = self._own_effect(name, holding, values)
                name = None
                continue
            options = subtask_options(k, tuple(values), holding, values[-1], None)
            if holding is None:
                return options
            name = options[0]
        return None

    def _own_effect(self, name: str, holding: str | None, values: list[str]) -> str | None:
        """What the human holds after doing `name`, and its effect on the KB it sees itself."""
        change = _OWN_EFFECT.get(name)
        if change is not None:
            kind, before, after = change
            for i, var in enumerate(self.k.knowledge.vars):
                if var.kind == kind and values[i].startswith(before):
                    values[i] = after
                    break
        gives = subtasks.SPECS[name].gives
        return holding if gives == "" else gives

    def _search(
        self,
        state: WorldState,
        human_subtask: str | None,
        human_next: tuple[str, ...] | None,
        human_kb: tuple[str, ...] | None,
    ) -> tuple[float, str]:
        r = state.robot
        statuses = self._statuses(state.grills, state.boards, state.sinks)
        candidates = [c for c in subtasks.available(r.holding) if self._sensible(c, statuses)]
        # The human picks at random among equally valuable next subtasks: a robot subtask is
        # worth its mean over them (the robot does not know which the human will pick).
        nexts: tuple[str | None, ...] = human_next or (None,)
        scored = [
            (sum(self._simulate(state, human_subtask, n, c, human_kb) for n in nexts) / len(nexts), c)
            for c in candidates
        ]
        return max(scored) if scored else (0.0, "place_on_counter")

    # -- the look-ahead -------------------------------------------------------------------------
    def _statuses(self, grills: list | tuple, boards: list | tuple, sinks: list | tuple) -> tuple[str, ...]:
        key = (tuple(grills), tuple(boards), tuple(sinks))
        found = self._status_memo.get(key)
        if found is None:
            lay = self.k.layout
            out = [grill_status(g, lay.cook_time) for g in grills]
            out += [board_status(b, lay.chop_time) for b in boards]
            out += [sink_status(s, lay.wash_time) for s in sinks]
            found = tuple(out)
            if len(self._status_memo) >= CACHE_LIMIT:
                self._status_memo.clear()
            self._status_memo[key] = found
        return found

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

    def _simulate(
        self,
        state: WorldState,
        human_subtask: str | None,
        human_next: str | None,
        robot_first: str,
        human_kb: tuple[str, ...] | None = None,
    ) -> float:
        cfg, lay = self.cfg, self.k.layout
        h, r = state.agents
        human = _Agent(h.pos, h.holding, human_subtask, 0, human_next)
        if human_kb is not None and cfg.stale_subtasks > 1:
            human.kb, human.stale = list(human_kb), cfg.stale_subtasks - 1
        agents = [human, _Agent(r.pos, r.holding, robot_first, 0)]
        # Grill contents as absolute ready times; boards and sinks as counts.
        cook = lay.cook_time
        ready: list[int | None] = [None if g is None else max(0, cook - g) for g in state.grills]
        boards, sinks = list(state.boards), list(state.sinks)
        delivered, orders = state.delivered, state.orders
        value, horizon, depth, time_cost = 0.0, cfg.abstract_horizon, cfg.abstract_depth, cfg.time_cost
        pows, needs, stations, legs, choices = self._pows, _NEEDS, _STATIONS, self._legs, self._choices
        completed, guard = 0, 0
        while completed < depth and delivered < orders and guard < 4 * depth:
            guard += 1
            who = HUMAN if agents[HUMAN].free_at <= agents[ROBOT].free_at else ROBOT
            a, other = agents[who], agents[1 - who]
            t = a.free_at
            if t >= horizon:
                break
            name = a.subtask
            need = None if name is None else needs[name]
            if name is not None and ((need == "*" and a.holding is not None) or need == a.holding):
                pass  # subtasks.can_start(name, a.holding): keep the current subtask
            elif a.then is not None and a.holding is None:
                # The human's first free choice is the one it made on its KB (possibly stale:
                # a redundant trip); from then on its KB matches the world.
                name, a.then = a.then, None
            elif a.kb is not None:
                name = self._stale_choice(a)
            else:
                grills_now = tuple([None if x is None else cook - max(0, x - t) for x in ready])
                key = (grills_now, tuple(boards), tuple(sinks), a.holding, other.holding, who)
                name = choices.get(key)
                if name is None:
                    if len(choices) >= CACHE_LIMIT:
                        choices.clear()
                    name = choices[key] = self._choose(grills_now, boards, sinks, a.holding, other.holding, who)
            a.subtask = None
            where = (a.pos, stations[name])
            leg = legs[where] if where in legs else self._leg(a.pos, name)
            if leg is None:
                a.free_at = t + 1
                continue
            target, dist = leg
            arrive = t + dist + 1
            a.pos = self.access.get(target, a.pos)
            gain, arrive = self._apply(name, a, arrive, target, ready, boards, sinks)
            if a.kb is not None and target in self.var_of:
                # The human sees the station it reached: its KB of it is the world's from now on.
                a.kb[self.var_of[target]] = self._seen(target, arrive, ready, boards, sinks)
                if gain is None:
                    # A stale errand (no steak, nothing chopped): having seen why, it chooses again.
                    a.free_at = arrive
                    continue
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
                value += gain * pows[arrive]
            value -= time_cost * (min(arrive, horizon) - t)
            a.free_at = arrive
            completed += 1
        return value

    def _stale_choice(self, a: _Agent) -> str:
        """The human's next subtask on its stale KB (the greedy rule's first option, as `_choose`);
        an empty-handed choice uses up one of its stale choices, and after the last its KB is the
        world's again."""
        kb = a.kb if a.kb is not None else []
        options = subtask_options(self.k, tuple(kb), a.holding, kb[-1], None)
        if a.holding is None:
            a.stale -= 1
            if a.stale <= 0:
                a.kb = None
        return options[0] if options else "place_on_counter"

    def _seen(self, target: Pos, t: int, ready: list[int | None], boards: list, sinks: list) -> str:
        """The status of the station at `target` at time t in the look-ahead (as KnowledgeModel's)."""
        i, kind, lay = self.slot[target], self.kind_of[target], self.k.layout
        if kind == "grill":
            x = ready[i]
            return grill_status(None if x is None else lay.cook_time - max(0, x - t), lay.cook_time)
        if kind == "board":
            return board_status(boards[i], lay.chop_time)
        return sink_status(sinks[i], lay.wash_time)

    def _choose(
        self, grills: tuple, boards: list, sinks: list, holding: str | None, partner: str | None, who: int
    ) -> str:
        """An agent's next subtask in the look-ahead, where the KB matches the world: the greedy
        rule (fixed order), the robot serving what its partner waits for first. A pure function
        of its arguments (memoised by `_simulate`)."""
        statuses = (*self._statuses(grills, boards, sinks), partner or "nothing")
        name = choose_subtask(self.k, statuses, holding, partner or "nothing", None)
        if who == ROBOT:
            name = self._unblock(statuses, holding, partner) or name
        return name

    def _leg(self, pos: Pos, name: str) -> tuple[Pos, int] | None:
        """Nearest station of the subtask's kind from pos and the steps to it (cached: positions
        and stations are few). Setting down is priced at the nearest counter, free or not: the
        value must depend only on its cache key, never on what earlier calls saw."""
        station = subtasks.SPECS[name].station
        key = (pos, station)
        if key in self._legs:
            return self._legs[key]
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
        gain = self.reward.get(name, 0.0)
        i = self.slot.get(target, -1)
        if name in _PICKUPS:
            a.holding = _GIVES[name]
            return 0.0, arrive
        if name == "place_on_counter":
            a.holding = None
            return 0.0, arrive
        if name in _PLACES:
            slots = ready if name == "place_meat" else boards if name == "place_onion" else sinks
            if slots[i] is not None:
                return self._to_counter(a, arrive)
            # A grill holds its ready time; a board or sink counts chops / rinses from 0.
            slots[i] = arrive + self._cook if name == "place_meat" else 0
            a.holding = None
            return gain, arrive
        if name == "chop_onion" or name == "wash_plate":
            work, needed = (boards, self._chop) if name == "chop_onion" else (sinks, self._wash)
            count = work[i]
            if count is None or count >= needed:
                return 0.0, arrive
            done = arrive + needed - count - 1  # one interact per remaining chop / rinse
            work[i] = needed
            return gain, done
        if name == "pickup_clean_plate":
            if sinks[i] is not None and sinks[i] >= self._wash:
                sinks[i], a.holding = None, tiles.CLEAN_PLATE
                return gain, arrive
            return 0.0, arrive
        if name == "pickup_steak":
            cooked = ready[i]
            if cooked is not None:
                done = max(arrive, cooked)  # wait at the grill for the steak
                ready[i], a.holding = None, tiles.STEAK_PLATE
                return gain, done
            return None, arrive
        if name == "pickup_garnish":
            if boards[i] is not None and boards[i] >= self._chop:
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


# The KB change the human makes itself by a subtask: (variable kind, status prefixes before, after).
_OWN_EFFECT: dict[str, tuple[str, tuple[str, ...], str]] = {
    "place_meat": ("grill", ("empty",), "cooking"),
    "place_onion": ("board", ("empty",), "onion:0"),
    "place_plate": ("sink", ("empty",), "dirty:0"),
    "chop_onion": ("board", ("onion",), "garnish"),
    "wash_plate": ("sink", ("dirty",), "clean"),
    "pickup_clean_plate": ("sink", ("clean",), "empty"),
    "pickup_steak": ("grill", ("cooking", "ready"), "empty"),  # it waits at the grill for the steak
    "pickup_garnish": ("board", ("garnish",), "empty"),
}


_PICKUPS = frozenset(("pickup_meat", "pickup_onion", "pickup_plate"))
_PLACES = frozenset(("place_meat", "place_onion", "place_plate"))
_GIVES = {name: spec.gives for name, spec in subtasks.SPECS.items()}
_NEEDS = {name: spec.needs for name, spec in subtasks.SPECS.items()}
_STATIONS = {name: spec.station for name, spec in subtasks.SPECS.items()}


def _as_agent(pos: Pos) -> AgentState:
    return AgentState(pos, START_FACING)
