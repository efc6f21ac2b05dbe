"""N model participants at once against one server, and a readable summary of what they saw."""

from __future__ import annotations

import asyncio
import secrets
from collections.abc import Callable
from typing import Any

from steakhouse.agents.humans import Population
from steakhouse.bots.frame_human import participant_human
from steakhouse.bots.mind import noise_levels
from steakhouse.bots.participant import BotReport, ModelParticipant
from steakhouse.domain.seeding import make_rng


def participant_noise(seed: int, mean: float) -> float:
    """Participant `seed`'s own noise level, drawn once from the spread around `mean`
    (bots/mind.py noise_levels), the same way `steakhouse power` draws its participants."""
    levels = noise_levels(mean)
    return levels[int(make_rng(seed, "participant", 0).integers(len(levels)))]


async def run_bots(
    base_url: str,
    study: str,
    n: int,
    *,
    seed: int = 0,
    noise: float = 0.1,
    kb_delay: int = 3,
    prefix: str | None = None,
    stagger_s: float = 0.05,
    concurrency: int | None = None,
    on_done: Callable[[BotReport], None] | None = None,
    simulated_clock: bool = False,
    population: Population | None = None,
) -> list[BotReport]:
    """Run `n` participants (seeds seed … seed+n-1), at most `concurrency` at once (default all),
    started `stagger_s` apart; one report each, in participant order. `on_done` is called as
    each finishes. `simulated_clock` (a pilot's own server, server/game/sim_clock.py): every
    frame is acknowledged and participants enter one after another in order, so the run does not
    depend on how the machine schedules them. `population`: each participant draws its simulated
    human from it once (bots/frame_human.py); without one, greedy participants with `noise`."""
    if n < 1:
        raise ValueError(f"need at least one participant, got {n}")
    prefix = prefix or f"bot-{secrets.token_hex(3)}"
    gate = asyncio.Semaphore(concurrency or n)
    turns = [asyncio.Event() for _ in range(n + 1)]
    turns[0].set()

    async def one(i: int) -> BotReport:
        async with gate:
            await asyncio.sleep((i % (concurrency or n)) * stagger_s)
            bot = ModelParticipant(
                base_url,
                study,
                f"{prefix}-{i}",
                seed=seed + i,
                noise=participant_noise(seed + i, noise),
                kb_delay=kb_delay,
                human=None if population is None else participant_human(population, seed + i, noise),
                acknowledge=simulated_clock,
                entry_turn=(turns[i], turns[i + 1]) if simulated_clock else None,
            )
            report = await bot.run()
        if on_done is not None:
            on_done(report)
        return report

    return list(await asyncio.gather(*(one(i) for i in range(n))))


def summary_lines(reports: list[BotReport]) -> list[str]:
    lines = []
    for r in reports:
        head = (
            f"{r.name}: {'ok' if r.ok else 'FAILED'} code={r.completion_code} participant={r.participant_id} "
            f"({r.seconds:.1f}s)"
        )
        lines.append(head)
        if r.error:
            lines.append(f"  error: {r.error}")
        for t in r.trials:
            end: dict[str, Any] = (t.end or {}).get("summary") or {}
            errors = ", ".join(f"{k}={v}" for k, v in sorted(t.errors.items())) or "none"
            lines.append(
                f"  trial {t.trial_id} {'practice' if t.practice else 'measured'} {t.layout}: "
                f"frames={t.frames} ticks={t.first_tick}..{t.last_tick} delivered={end.get('delivered')}/"
                f"{end.get('orders')} completed={end.get('completed')} robot_seen={t.robot_seen} "
                f"visible_mean={t.visible_tiles_mean} picks={t.picks} interrupts={t.interrupts} "
                f"reconnects={t.reconnects} errors={errors}"
            )
        if r.questionnaires:
            lines.append(f"  questionnaires answered: {r.questionnaires}")
    ok = sum(r.ok for r in reports)
    lines.append(f"{ok}/{len(reports)} participants reached the completion code")
    return lines
