"""The simulated clock of a pilot's in-process server: a tick happens when the planner has
decided and the model participant has answered the last frame, not when the wall clock says.

On the wall clock (every real study) a tick comes every 1/tick_hz seconds whatever is ready: a
planner that is late gives a fallback move (a deadline miss), a participant's input that is late
lands on a later tick. On a loaded machine both happen more often, so a pilot's numbers would
depend on the machine's load. On this clock a trial's tick t+1 waits for (a) the planner's
decision about the state after tick t, computed without a time budget (as `steakhouse power`
and `simulate` decide), and (b) the participant's acknowledgement of the frame of tick t
(`{"type": "ping", "tick": t}`, sent after its answer to that frame, so the answer is applied
first). The trial's running time advances one period per tick, so a time limit ends it at the
same tick as on an ideal server. Trial seeds come from the pilot's seed, the participant's
recruitment id and the trial's position (`trial_seed`), so the same pilot seed replays the
same trials on any machine.

It cannot be switched on for a real study: there is no setting, environment variable or
command-line option for it. Only code that builds the app's state itself passes one
(bots/pilot.py's in-process server on its temporary SQLite file), and the app refuses it with
any other database (`check_database`).
"""

from __future__ import annotations

import asyncio
import logging
import math
import zlib
from dataclasses import dataclass

from steakhouse.domain.seeding import make_rng
from steakhouse.server.game.trial_time import RunClock

log = logging.getLogger(__name__)

# A participant that never acknowledges would stall its trial for ever; after this long the
# tick goes ahead (and a warning says the pilot is no longer load-independent).
REPLY_STALL_S = 120.0
NO_DEADLINE = math.inf  # a decision's deadline on this clock: it is always waited for


class SimulatedClockRefused(RuntimeError):
    pass


@dataclass(frozen=True, slots=True)
class SimulatedClock:
    """The pilot server's clock. `seed` seeds its trials (the pilot's --seed)."""

    seed: int

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise ValueError(f"seed must be non-negative, got {self.seed}")

    def trial_seed(self, external_key: str, position: int) -> int:
        """The seed of a participant's trial at `position` (a pure function of the pilot seed,
        the recruitment id and the position: the same pilot gets the same trials)."""
        key = zlib.crc32(f"{external_key}\x1f{position}".encode())
        return int(make_rng(self.seed, "participant", key).integers(2**63 - 1))

    def run_clock(self, tick_hz: float, elapsed_s: float = 0.0) -> TickedRunClock:
        return TickedRunClock(elapsed_s=elapsed_s, period=1.0 / tick_hz)


def check_database(url: str) -> None:
    """The simulated clock is for a pilot's own throwaway SQLite database only."""
    if not url.startswith("sqlite"):
        raise SimulatedClockRefused("the simulated clock runs only on a pilot's own SQLite database")


@dataclass
class TickedRunClock(RunClock):
    """A trial's running time on the simulated clock: one period per tick played."""

    period: float = 0.25

    def start(self, now: float) -> None:
        self.since = None

    def stop(self, now: float) -> None:
        self.since = None

    def read(self, now: float) -> float:
        return self.elapsed_s

    def advance(self) -> None:
        self.elapsed_s += self.period


@dataclass
class ReplyGate:
    """The newest frame tick the trial's participant has acknowledged, and a wake-up for the
    tick loop that waits for it."""

    replied: int = -1
    event: asyncio.Event | None = None

    def note(self, tick: int) -> None:
        if tick > self.replied:
            self.replied = tick
            if self.event is not None:
                self.event.set()

    async def wait_for(self, tick: int, trial_id: str) -> None:
        """Until frame `tick` is acknowledged (or REPLY_STALL_S passed: logged)."""
        while self.replied < tick:
            self.event = self.event or asyncio.Event()
            self.event.clear()
            try:
                await asyncio.wait_for(self.event.wait(), REPLY_STALL_S)
            except TimeoutError:
                log.warning(
                    "trial %s: no acknowledgement of frame %d in %.0f s; ticking on (this pilot now depends on load)",
                    trial_id,
                    tick,
                    REPLY_STALL_S,
                )
                return
