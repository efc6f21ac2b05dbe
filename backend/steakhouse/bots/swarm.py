"""N scripted participants at once against one server, and a readable summary of what they saw."""

from __future__ import annotations

import asyncio
import secrets
from typing import Any

from steakhouse.bots.participant import BotReport, ScriptedParticipant


async def run_bots(
    base_url: str,
    study: str,
    n: int,
    *,
    seed: int = 0,
    interrupt_rate: float = 0.02,
    prefix: str | None = None,
    stagger_s: float = 0.05,
) -> list[BotReport]:
    """Run `n` participants concurrently (started `stagger_s` apart); one report each."""
    prefix = prefix or f"bot-{secrets.token_hex(3)}"

    async def one(i: int) -> BotReport:
        await asyncio.sleep(i * stagger_s)
        bot = ScriptedParticipant(base_url, study, f"{prefix}-{i}", seed=seed + i, interrupt_rate=interrupt_rate)
        return await bot.run()

    return list(await asyncio.gather(*(one(i) for i in range(n))))


def summary_lines(reports: list[BotReport]) -> list[str]:
    lines = []
    for r in reports:
        head = f"{r.name}: {'ok' if r.ok else 'FAILED'} code={r.completion_code} participant={r.participant_id} ({r.seconds:.1f}s)"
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
