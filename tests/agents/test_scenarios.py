"""The paper's Sec. VI-D behaviours as rates over 20 seeds, with the default (the paper's) planner:
each scripted situation as its figure shows it (sim/behaviours.py defines the situations and the
detectors), fov_aware against baseline on the same seeds. Rates, not single picked seeds.

Where the paper's planner does not show a behaviour, the test asserts the rate measured, says so
and says why: an expected-rate test, not an xfail. Measured (seeds 0-19): reveal_onion 0.90 vs
0.15, stay_in_view 1.00 vs 0.00, wait_for_steak 0.00 vs 0.00, staircase 0.00 vs 0.00
(`steakhouse experiment behaviours`, docs/results/behaviours.md).
"""

from __future__ import annotations

import pytest
from steakhouse.sim.behaviours import Rate, behaviour_rates, waiting_pays

SEEDS = 20


@pytest.fixture(scope="module")
def rates() -> dict[str, Rate]:
    return {r.scenario: r for r in behaviour_rates(SEEDS, 0)}


def shown(r: Rate) -> None:
    """The behaviour is the FOV-aware robot's, not the baseline's."""
    assert r.n == SEEDS
    assert r.rate("fov_aware") >= 0.7, r
    assert r.rate("baseline") <= 0.3, r
    assert r.rate("fov_aware") - r.rate("baseline") >= 0.4 and r.p < 0.01, r


def test_fig3_reveals_the_onion(rates: dict[str, Rate]) -> None:
    """peninsula_3: fov_aware steps off its way to the board, into the path of the human walking to
    the onion dispenser, until the human has seen the onion; the baseline puts it on the board
    unseen (measured 18/20 vs 3/20)."""
    shown(rates["reveal_onion"])


def test_stays_in_view_with_the_plate(rates: dict[str, Rate]) -> None:
    """u_shaped_3: holding a just-taken plate, fov_aware lingers in the view of the human walking
    toward it for kb_delay ticks before going to the sink; the baseline walks on (20/20 vs 0/20)."""
    shown(rates["stay_in_view"])


def test_fig4_the_paper_planner_does_not_wait_for_the_steak(rates: dict[str, Rate]) -> None:
    """u_shaped_3, the human passing the robot on its way to the cooked steak: neither planner holds
    the plate pickup back until the human can see it (measured 0/20 and 0/20). With the paper's
    value (Eq. 2: task costs and rewards only) there is nothing to wait for here: see the next
    test, a prompt pickup costs the human no trip at all; waiting only shrinks its KB gap."""
    r = rates["wait_for_steak"]
    assert r.rate("fov_aware") <= 0.1 and r.rate("baseline") <= 0.1, r


def test_fig4_waiting_would_buy_a_smaller_kb_gap_and_no_task_cost() -> None:
    """A scripted robot in the Fig. 4 situation, over 60 ticks and seeds 0-4: taking the plate at
    once never sends the human for a redundant plate and never misdirects it, so no task cost tells
    a wait from a prompt pickup; waiting 10 ticks (until the human has turned round) leaves its KB
    wrong fewer variable-ticks in total (measured 75 vs 106) - the one thing Eq. 2 does not count."""
    prompt = [waiting_pays(0, s) for s in range(5)]
    waited = [waiting_pays(10, s) for s in range(5)]
    assert not any(p["fetched"] or p["misdirected"] for p in prompt), prompt
    assert not any(w["fetched"] or w["misdirected"] for w in waited), waited
    assert sum(int(w["kb_gap"]) for w in waited) < sum(int(p["kb_gap"]) for p in prompt), (prompt, waited)


def test_fig5_the_paper_planner_takes_no_staircase(rates: dict[str, Rate]) -> None:
    """island_1, the robot carrying an onion to the board while the human walks up the other side:
    neither planner's path is a staircase inside the human's FOV (measured 0/20 and 0/20). The
    FOV-aware robot does bend its way so that the human sees the onion before it reaches the board
    (20/20 vs 0/20, 'human informed' in docs/results/behaviours.md), but its path has fewer than
    STAIR_TURNS turns or spends under half its ticks in view: not the figure's steps."""
    r = rates["staircase"]
    assert r.rate("fov_aware") <= 0.1 and r.rate("baseline") <= 0.1, r
