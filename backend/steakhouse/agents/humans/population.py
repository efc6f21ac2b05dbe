"""Participants who differ: trait values drawn once per participant from a population.

A `Population` is a model and, per trait (one of the model's parameters), a normal distribution
(mean, sd) cut to the parameter's valid range (and rounded for whole-number parameters).
`draw(rng)` gives one participant's `HumanSpec`; the caller draws once per participant and keeps
the spec for all its trials, so its trials share its traits. Traits not named keep the model's
defaults. `parse_population(model, ["tau=0.5:0.2", ...])` reads the CLI form TRAIT=MEAN:SD.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from steakhouse.agents.humans.registry import HumanSpec, make_human, model_params


@dataclass(frozen=True)
class Trait:
    name: str
    mean: float
    sd: float


@dataclass(frozen=True)
class Population:
    model: str
    traits: tuple[Trait, ...] = ()

    def __post_init__(self) -> None:
        declared = model_params(self.model)
        for t in self.traits:
            if t.name not in declared:
                make_human(self.model, {t.name: t.mean})  # raises the registry's did-you-mean error
            param = declared[t.name]
            if not param.low <= t.mean <= param.high:
                raise ValueError(
                    f"population of {self.model!r}: mean of {t.name} must be in [{param.low:g}, {param.high:g}], "
                    f"got {t.mean}"
                )
            if not t.sd >= 0:
                raise ValueError(f"population of {self.model!r}: sd of {t.name} must be >= 0, got {t.sd}")

    def draw(self, rng: np.random.Generator) -> HumanSpec:
        """One participant's traits (one normal draw per trait, in the order given)."""
        declared = model_params(self.model)
        values: dict[str, float] = {}
        for t in self.traits:
            param = declared[t.name]
            x = float(np.clip(t.mean + t.sd * rng.standard_normal(), param.low, param.high))
            values[t.name] = round(x) if param.kind is int else x
        return make_human(self.model, values)

    def describe(self) -> dict[str, object]:
        return {"human": self.model, "population": {t.name: {"mean": t.mean, "sd": t.sd} for t in self.traits}}


def parse_population(model: str, specs: Sequence[str]) -> Population:
    """`TRAIT=MEAN:SD` strings (SD may be left out: 0) for model `model`; ValueError if malformed."""
    traits = []
    for text in specs:
        key, sep, rest = text.partition("=")
        mean_text, _, sd_text = rest.partition(":")
        try:
            mean, sd = float(mean_text), float(sd_text or 0.0)
        except ValueError:
            raise ValueError(f"population trait must be TRAIT=MEAN:SD, got {text!r}") from None
        if not sep or not key.strip():
            raise ValueError(f"population trait must be TRAIT=MEAN:SD, got {text!r}")
        traits.append(Trait(key.strip(), mean, sd))
    return Population(model, tuple(traits))
