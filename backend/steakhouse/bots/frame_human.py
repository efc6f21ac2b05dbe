"""Which simulated people a pilot's model participants can be, and each one's traits.

A pilot's participant plays from its masked frames (bots/mind.py): it picks subtasks and
interrupts, and the server walks its avatar. Of the simulated humans (agents/humans/), those
whose departure from the greedy human is about choosing or perceiving can be played that way:

- `greedy`: the greedy rule, with the pilot's `--noise` (random or late picks, bots/mind.py);
- `epsilon` (epsilon): a random offered subtask with probability epsilon at each pick;
- `mismatch` (fov_degrees, kb_delay): its own cone inside the frame's (a wider cone than the
  study's cannot see more than the server sends) and its own KB delay.

`slow`, `boltzmann` and `forgetful` act on the engine's ticks or need the engine's view of the
world; they are refused here with a pointer to `steakhouse power`, which plays them.

A participant draws its traits once (`Population.draw`, its own seeded stream) and keeps them
for all its trials.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from steakhouse.agents.humans import HumanSpec, Population
from steakhouse.domain.seeding import make_rng

PILOT_MODELS = ("greedy", "epsilon", "mismatch")
POPULATION_DRAW = 1 << 20  # the participant stream's index for its trait draw (trials use 1, 2, ...)


@dataclass(frozen=True, slots=True)
class FrameHuman:
    """One model participant's traits, as the frame-based mind plays them."""

    noise: float = 0.0  # random-or-late pick probability (the greedy human's --noise)
    epsilon: float = 0.0  # random pick probability
    fov_degrees: float | None = None  # its own cone (None: all the frame shows)
    kb_delay: int | None = None  # its own KB delay (None: the study's)


def check_pilot_model(name: str) -> None:
    if name not in PILOT_MODELS:
        raise ValueError(
            f"human {name!r} cannot play a pilot (its participants pick from frames: {', '.join(PILOT_MODELS)}); "
            "`steakhouse power` plays every model"
        )


def frame_human(spec: HumanSpec, noise: float) -> FrameHuman:
    """A simulated human's traits for a pilot participant (ValueError for models it cannot play)."""
    check_pilot_model(spec.name)
    params: dict[str, Any] = spec.params_dict
    if spec.name == "epsilon":
        return FrameHuman(epsilon=float(params["epsilon"]))
    if spec.name == "mismatch":
        fov, delay = params.get("fov_degrees"), params.get("kb_delay")
        return FrameHuman(
            fov_degrees=None if fov is None else float(fov), kb_delay=None if delay is None else int(delay)
        )
    return FrameHuman(noise=noise)


def participant_human(population: Population, seed: int, noise: float) -> FrameHuman:
    """Participant `seed`'s traits, drawn once from the population."""
    return frame_human(population.draw(make_rng(seed, "participant", POPULATION_DRAW)), noise)
