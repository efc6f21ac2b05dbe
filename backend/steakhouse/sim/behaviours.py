"""The paper's Sec. VI-D behaviours as rates: four scripted situations, each set up as its figure
shows, run over many seeds with both planners; per planner the share of seeds on which the
behaviour appears, and Fisher's exact two-sided test of the two shares.

Each situation (sim/situation.py) is a hand-made world state on a real layout; the simulated human
acts on its own KB, stale in the variable that matters (it believes the robot's hands are empty).
The seed drives the planner's exploration rollouts (and any path tie-breaks), the one source of
variation between runs of a situation. A detector reads one recorded run and says whether the
behaviour appeared in it, inside the situation's window of ticks. "Informed" below means the
human's KB says the robot holds the object while it does, which needs the robot in the human's
FOV for kb_delay (3) consecutive ticks — the KB rule, not a second visibility test.

- `reveal_onion` (Fig. 3, peninsula_3): the robot holds an onion for the board; the human walks
  to the onion dispenser, which it would not do knowing about the robot's onion. Appears when the
  robot puts the onion on the board within the window and the human was informed before (or at)
  that tick. The baseline, walking straight to the board, is not watched long enough.
- `wait_for_steak` (Fig. 4, u_shaped_3, the study's ∩-shaped kitchen): the human, holding a
  clean plate, passes the robot on its way to pick up the cooked steak at the grill (garnish ready
  on the board, the sink empty); the robot, beside the plate dispenser, is to take a dirty plate
  for the sink. Appears when the robot takes the plate within the window at a tick when it stands
  in the human's FOV, and the human is informed before the plate goes into the sink (or the window
  ends): the pickup was held back until it could be seen, instead of done behind the human's back.
- `staircase` (Fig. 5, island_1, the study's island kitchen): the robot carries an onion up the
  left of the island to the board while the human carries a dirty plate up the right and along
  the top to the sink (having washed it, it would fetch an onion). Appears when the robot loads the onion within the
  window, its moves until then change between horizontal and vertical at least `STAIR_TURNS` times
  (a staircase, not the one-turn L of a shortest path), and it stood in the human's FOV on at least
  half of those ticks.
- `stay_in_view` (u_shaped_3): the robot has just taken a dirty plate; the human, carrying a dish
  to the serving counter, walks toward it and would fetch a second plate after serving. Appears
  when the robot, holding the plate, stays in the human's FOV for kb_delay consecutive ticks
  before it loads the sink, the load within the window.

Beside each behaviour the text table counts the seeds on which the human was informed at all
(`human_informed`: its KB registered the object before the robot put it into its station, or by
the window's end), whatever the robot's way of getting there.

`waiting_pays` replays the Fig. 4 situation with a scripted robot that takes the plate after a
given wait, to measure what waiting would buy the human (its redundant trips, misdirected ticks
and KB gap), whatever a planner decides.

`behaviour_rates` runs every situation for seeds seed … seed+n-1 with both planners (the same
seeds), `format_rates` prints the table. Parameters are the planners' defaults unless given.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from scipy import stats

from steakhouse.agents.context import kitchen
from steakhouse.domain import subtasks, tiles
from steakhouse.domain.layout import resolve_layout
from steakhouse.domain.seeding import make_rng
from steakhouse.domain.state import ROBOT, Action, AgentState, WorldState
from steakhouse.sim.runner import map_ordered
from steakhouse.sim.situation import (
    NOTHING,
    Run,
    ScriptedRobot,
    Setup,
    human_fetched,
    informed,
    kb_gap_total,
    misdirected,
    robot_event,
    robot_path,
    run_scripted,
    run_situation,
    seen_streak,
)

KB_DELAY = 3  # the default: the human's and the fov_aware model's
STAIR_TURNS = 3  # axis changes that make a staircase (an L has one)
PLANNERS = ("fov_aware", "baseline")


def reveal_onion(r: Run) -> bool:
    loaded = robot_event(r, "load", tiles.ONION)
    return loaded is not None and informed(r, tiles.ONION, until=loaded + 1) is not None


def wait_for_steak(r: Run) -> bool:
    taken = robot_event(r, "dispense", tiles.DIRTY_PLATE)
    if taken is None or not r.ticks[taken].robot_seen:
        return False
    loaded = robot_event(r, "load", tiles.DIRTY_PLATE)
    return informed(r, tiles.DIRTY_PLATE, until=None if loaded is None else loaded + 1) is not None


def axis_changes(path: Sequence[tuple[int, int]]) -> int:
    """How often consecutive moves switch between horizontal and vertical (stays are skipped)."""
    axes = [a[0] != b[0] for a, b in itertools.pairwise(path) if a != b]  # True: horizontal
    return sum(x != y for x, y in itertools.pairwise(axes))


def staircase(r: Run) -> bool:
    loaded = robot_event(r, "load", tiles.ONION)
    if loaded is None:
        return False
    seen = sum(t.robot_seen for t in r.ticks[: loaded + 1])
    return axis_changes(robot_path(r, until=loaded)) >= STAIR_TURNS and 2 * seen >= loaded + 1


def stay_in_view(r: Run) -> bool:
    loaded = robot_event(r, "load", tiles.DIRTY_PLATE)
    return loaded is not None and seen_streak(r, tiles.DIRTY_PLATE, until=loaded + 1) >= KB_DELAY


@dataclass(frozen=True)
class Scenario:
    name: str
    figure: str  # where in the paper
    setup: Setup
    ticks: int  # the window
    detect: Callable[[Run], bool]
    obj: str  # what the robot carries to the station: what the human should learn about


def human_informed(r: Run, obj: str) -> bool:
    """The secondary measure beside each behaviour: the human's KB registered the robot holding
    `obj` before (or at) the tick the robot put it into its station, or by the window's end."""
    loaded = robot_event(r, "load", obj)
    return informed(r, obj, until=None if loaded is None else loaded + 1) is not None


SCENARIOS: tuple[Scenario, ...] = (
    Scenario(
        "reveal_onion",
        "Fig. 3",
        # The human (3,3) is about to walk right along row 2 to the onion dispenser (11,2); the
        # grill is cooking. The robot (8,4) holds an onion for the board (4,1), to its left.
        Setup(
            "peninsula_3",
            AgentState((3, 3), (0, -1)),
            AgentState((8, 4), (1, 0), tiles.ONION),
            grills=(3,),
            stale=NOTHING,
        ),
        20,
        reveal_onion,
        tiles.ONION,
    ),
    Scenario(
        "wait_for_steak",
        "Fig. 4",
        # The human (10,2), facing left with a clean plate, walks past the robot (9,3), facing
        # north below the plate dispenser (9,1), to the ready steak on the grill (7,1); then the
        # garnish on the board (4,1), then it turns round to serve at (11,2).
        Setup(
            "u_shaped_3",
            AgentState((10, 2), (-1, 0), tiles.CLEAN_PLATE),
            AgentState((9, 3), (0, -1)),
            grills=(10,),
            boards=(2,),
            sinks=(None,),
            stale=NOTHING,
        ),
        24,
        wait_for_steak,
        tiles.DIRTY_PLATE,
    ),
    Scenario(
        "staircase",
        "Fig. 5",
        # The robot (3,7) carries an onion up the left aisle toward the board (6,4) on the island;
        # the human (12,7) carries a dirty plate up the right aisle and along the top to the sink
        # (5,0), its FOV sweeping across the robot's way; having washed it, it would fetch an onion.
        Setup(
            "island_1",
            AgentState((12, 7), (0, -1), tiles.DIRTY_PLATE),
            AgentState((3, 7), (0, -1), tiles.ONION),
            grills=(3,),
            boards=(None,),
            sinks=(None,),
            stale=NOTHING,
        ),
        22,
        staircase,
        tiles.ONION,
    ),
    Scenario(
        "stay_in_view",
        "Sec. VI-D",
        # The robot (9,2) has just taken a dirty plate at the dispenser (9,1), the sink (2,3) far
        # to its left; the human (9,6) carries a dish up to the serving counter (11,2).
        Setup(
            "u_shaped_3",
            AgentState((9, 6), (1, 0), tiles.DISH),
            AgentState((9, 2), (0, -1), tiles.DIRTY_PLATE),
            grills=(3,),
            boards=(0,),
            sinks=(None,),
            stale=NOTHING,
        ),
        20,
        stay_in_view,
        tiles.DIRTY_PLATE,
    ),
)
SCENARIO_NAMES = tuple(s.name for s in SCENARIOS)


def scenario(name: str) -> Scenario:
    for s in SCENARIOS:
        if s.name == name:
            return s
    raise KeyError(f"unknown scenario {name!r}; known: {', '.join(SCENARIO_NAMES)}")


def appears(name: str, planner: str, seed: int, params: tuple[tuple[str, Any], ...] = ()) -> tuple[bool, bool]:
    """Whether the behaviour appears in one run, and whether the human was informed (the unit of
    work a worker process runs)."""
    sc = scenario(name)
    r = run_situation(sc.setup, planner, seed=seed, ticks=sc.ticks, params=dict(params))
    return sc.detect(r), human_informed(r, sc.obj)


@dataclass(frozen=True)
class Rate:
    scenario: str
    figure: str
    n: int
    hits: dict[str, int]  # planner -> seeds on which the behaviour appeared
    p: float  # Fisher's exact test, two-sided
    informed: dict[str, int]  # planner -> seeds on which the human was informed (human_informed)

    def rate(self, planner: str) -> float:
        return self.hits[planner] / self.n

    def to_json(self, planners: tuple[str, str]) -> dict[str, Any]:
        fov, base = planners
        return {"fov_aware": self.rate(fov), "baseline": self.rate(base), "p": self.p, "n": self.n}


def behaviour_rates(
    n: int = 20,
    seed: int = 0,
    *,
    names: Sequence[str] = SCENARIO_NAMES,
    planners: tuple[str, str] = PLANNERS,
    params: Mapping[str, Any] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> list[Rate]:
    """Each scenario over seeds seed … seed+n-1 with both planners (the FOV-aware one first)."""
    if n < 1:
        raise ValueError(f"need at least one seed, got {n}")
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    for name in names:
        scenario(name)  # fail fast on an unknown name
    frozen = tuple(sorted((params or {}).items()))
    jobs = [(name, p, s, frozen) for name in names for p in planners for s in range(seed, seed + n)]
    found = map_ordered(appears, jobs, workers=workers, scheduler=scheduler)
    out = []
    for name in names:
        mine = [(pl, f) for (nm, pl, _, _), f in zip(jobs, found, strict=True) if nm == name]
        hits = {p: sum(f[0] for pl, f in mine if pl == p) for p in planners}
        told = {p: sum(f[1] for pl, f in mine if pl == p) for p in planners}
        p_value = float(stats.fisher_exact([[hits[p], n - hits[p]] for p in planners]).pvalue)
        out.append(Rate(name, scenario(name).figure, n, hits, p_value, told))
    return out


# --- would waiting pay? (Fig. 4, with a scripted robot) -----------------------------------------


def plate_after(wait: int, seed: int) -> ScriptedRobot:
    """A scripted robot for wait_for_steak: stay `wait` ticks, then take a plate and walk the
    shortest way to the sink and load it; then stay."""
    layout = resolve_layout(scenario("wait_for_steak").setup.layout)
    k = kitchen(layout)

    def act(state: WorldState, i: int) -> Action:
        if i < wait or (state.robot.holding is None and state.sinks[0] is not None):
            return Action.STAY
        name = "pickup_plate" if state.robot.holding is None else "place_plate"
        return subtasks.next_action(layout, k.paths, state, ROBOT, name, make_rng(seed, "robot", state.tick))

    return act


def waiting_pays(wait: int, seed: int = 0, ticks: int = 60) -> dict[str, int | bool]:
    """The human's cost of the plate taken after `wait` ticks, over `ticks`: whether it fetched a
    plate itself, its misdirected ticks and its KB-gap variable-ticks."""
    r = run_scripted(scenario("wait_for_steak").setup, plate_after(wait, seed), seed=seed, ticks=ticks)
    return {"fetched": human_fetched(r, tiles.DIRTY_PLATE), "misdirected": misdirected(r), "kb_gap": kb_gap_total(r)}


def format_waiting(seeds: Sequence[int] = range(5), waits: Sequence[int] = (0, 10), ticks: int = 60) -> str:
    """The Fig. 4 what-if as text: the human's cost with the plate taken after each wait."""
    lines = [
        f"Fig. 4 what-if: a scripted robot takes the plate after W ticks (seeds {seeds[0]}-{seeds[-1]}, {ticks} ticks)"
    ]
    for w in waits:
        out = [waiting_pays(w, s, ticks) for s in seeds]
        lines.append(
            f"  W={w:>2}: human fetched a plate itself on {sum(bool(o['fetched']) for o in out)}/{len(out)} seeds, "
            f"misdirected ticks {sum(int(o['misdirected']) for o in out)}, "
            f"KB-gap variable-ticks {sum(int(o['kb_gap']) for o in out)}"
        )
    return "\n".join(lines)


def format_rates(rates: Sequence[Rate], planners: tuple[str, str] = PLANNERS) -> str:
    fov, base = planners
    header = ("scenario", "figure", "n", fov, base, "difference", "Fisher p", f"human informed {fov}/{base}")
    rows = [
        (
            r.scenario,
            r.figure,
            str(r.n),
            f"{r.rate(fov):.2f} ({r.hits[fov]})",
            f"{r.rate(base):.2f} ({r.hits[base]})",
            f"{r.rate(fov) - r.rate(base):+.2f}",
            f"{r.p:.2g}",
            f"{r.informed[fov]}/{r.informed[base]}",
        )
        for r in rates
    ]
    widths = [max(len(row[i]) for row in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in (header, *rows)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
