"""The environments' rewards, chosen by the `reward` option (both agents get the team's reward).

`"time"` (the default): +1 for every dish served at the tick, minus `step_cost` (default 0.01)
  every tick. The human serves every order alone, so the dishes alone cannot tell a helping
  robot from an idle one; the step cost can: an episode finished in fewer ticks scores more.
`"shaped"`: "time" plus potential-based progress shaping, F = gamma * phi(s') - phi(s) with
  `shaping_gamma` (default 0.99: set it to the trainer's discount). The potential phi counts
  the work toward the dishes still to serve (meat grilling, onions chopped, plates washed,
  steaks plated, dishes ready; see `potential`), so a step that advances the work is rewarded
  when it happens, not only when the dish is served. Shaping of this form leaves the optimal
  policy unchanged (Ng, Harada & Russell 1999); phi of the terminal state is 0.
`"dishes"`: +1 for every dish served, minus `step_cost` (default 0): the environments'
  original reward, kept for comparison.

None of them contains an outcome measure of the studies (KB gap, interruptions): those are
reported in `info`, never rewarded.
"""

from __future__ import annotations

from typing import Final

from steakhouse.domain import tiles
from steakhouse.domain.layout import Layout
from steakhouse.domain.state import WorldState

REWARDS: Final = ("time", "shaped", "dishes")
DEFAULT_STEP_COST: Final = {"time": 0.01, "shaped": 0.01, "dishes": 0.0}

# Work done toward one dish, by where it stands (a dish is worth 1 when served). Stages of the
# same ingredient rise along the recipe, so carrying it on is always worth more than dropping it.
_HELD: Final = {
    tiles.MEAT: 0.10,
    tiles.ONION: 0.05,
    tiles.DIRTY_PLATE: 0.05,
    tiles.CLEAN_PLATE: 0.20,
    tiles.STEAK_PLATE: 0.60,
    tiles.DISH: 0.90,
}
_GRILL: Final = (0.15, 0.30)  # meat on the grill: from just placed to cooked
_BOARD: Final = (0.10, 0.20)  # onion on the board: to garnish
_SINK: Final = (0.10, 0.20)  # plate in the sink: to clean


def _station(value: int | None, total: int, span: tuple[float, float]) -> float:
    if value is None:
        return 0.0
    low, high = span
    return low + (high - low) * min(1.0, value / total)


def potential(layout: Layout, state: WorldState) -> float:
    """phi(s): the work in progress toward the dishes still to serve, as a fraction of dishes.
    Each kind of item counts at most once per order left (ten grilled steaks for one order are
    worth one), so the potential is bounded by the orders left; 0 once all are served."""
    left = state.orders_left
    if left <= 0:
        return 0.0
    items: dict[str, list[float]] = {}
    for agent in state.agents:
        if agent.holding is not None:
            items.setdefault(agent.holding, []).append(_HELD[agent.holding])
    for _, obj in state.counters:
        items.setdefault(obj, []).append(_HELD[obj])
    stations = (
        (tiles.MEAT, state.grills, layout.cook_time, _GRILL),
        (tiles.ONION, state.boards, layout.chop_time, _BOARD),
        (tiles.DIRTY_PLATE, state.sinks, layout.wash_time, _SINK),
    )
    for kind, values, total, span in stations:
        for value in values:
            if value is not None:
                items.setdefault("@" + kind, []).append(_station(value, total, span))
    return sum(sum(sorted(worths, reverse=True)[:left]) for worths in items.values())


def check_reward(reward: str, step_cost: float | None, shaping_gamma: float) -> tuple[str, float, float]:
    """(reward, step cost, shaping gamma) checked, the step cost defaulted for the reward."""
    if reward not in REWARDS:
        raise ValueError(f"reward must be one of {', '.join(REWARDS)}, got {reward!r}")
    cost = DEFAULT_STEP_COST[reward] if step_cost is None else float(step_cost)
    if not cost >= 0:
        raise ValueError(f"step_cost must be >= 0, got {step_cost!r}")
    if not 0.0 < float(shaping_gamma) <= 1.0:
        raise ValueError(f"shaping_gamma must be in (0, 1], got {shaping_gamma!r}")
    return reward, cost, float(shaping_gamma)


def team_reward(
    layout: Layout, before: WorldState, after: WorldState, reward: str, step_cost: float, gamma: float
) -> float:
    """The reward of the tick that led from `before` to `after` (module docstring)."""
    value = float(after.delivered - before.delivered) - step_cost
    if reward == "shaped":
        end = 0.0 if after.done else potential(layout, after)
        value += gamma * end - potential(layout, before)
    return value
