"""The simulated humans by name: `make_human(name, params)` validates and gives a `HumanSpec`, a
hashable, picklable value (a RunConfig field, a job sent to a worker) that builds the human for a
kitchen with `spec.build(kitchen)`."""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from steakhouse.agents.context import Kitchen
from steakhouse.agents.humans import boltzmann, epsilon, forgetful, greedy, mismatch, slow
from steakhouse.agents.humans.base import Param, SimulatedHuman

_MODELS: dict[str, ModuleType] = {
    "greedy": greedy,
    "boltzmann": boltzmann,
    "epsilon": epsilon,
    "mismatch": mismatch,
    "forgetful": forgetful,
    "slow": slow,
}


def human_names() -> tuple[str, ...]:
    return tuple(_MODELS)


def model_params(name: str) -> dict[str, Param]:
    """The parameters model `name` takes (ValueError for an unknown model)."""
    return dict(_module(name).PARAMS)


def _module(name: str) -> ModuleType:
    module = _MODELS.get(name)
    if module is None:
        raise ValueError(f"unknown human model {name!r}{_did_you_mean(name, _MODELS)}; known: {', '.join(_MODELS)}")
    return module


def _did_you_mean(word: str, known: Mapping[str, Any]) -> str:
    close = difflib.get_close_matches(word, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


@dataclass(frozen=True)
class HumanSpec:
    """A simulated human by name and validated parameters (sorted (key, value) pairs, every
    parameter of the model present, None for 'never' or 'the robot's value')."""

    name: str = "greedy"
    params: tuple[tuple[str, Any], ...] = ()

    @property
    def params_dict(self) -> dict[str, Any]:
        return dict(self.params)

    @property
    def label(self) -> str:
        """e.g. "greedy", "boltzmann(tau=0.5)"."""
        declared = _module(self.name).PARAMS
        shown = ", ".join(
            f"{k}={'inf' if v is None else v}" for k, v in self.params if v is not None or declared[k].allow_none
        )
        return f"{self.name}({shown})" if shown else self.name

    def describe(self) -> dict[str, Any]:
        """For JSON rows: {"human": name, "human_params": {...}} (None reads 'never' / 'the robot's')."""
        return {"human": self.name, "human_params": self.params_dict}

    def build(self, kitchen: Kitchen, perfect_perception: bool = False) -> SimulatedHuman:
        """The human for `kitchen` (the robot's kitchen: a mismatch human derives its own)."""
        module: Any = _module(self.name)
        human: SimulatedHuman = module.make(kitchen, self.params_dict, perfect_perception)
        return human


GREEDY = HumanSpec()


def make_human(name: str = "greedy", params: Mapping[str, Any] | None = None) -> HumanSpec:
    """The validated spec of model `name` with `params` (the rest at their defaults). ValueError,
    with a did-you-mean where one fits, for an unknown model or parameter or a bad value."""
    declared = _module(name).PARAMS
    given = dict(params or {})
    for key in given:
        if key not in declared:
            takes = f"; it takes {', '.join(declared)}" if declared else "; it takes no parameters"
            raise ValueError(f"human {name!r} has no parameter {key!r}{_did_you_mean(key, declared)}{takes}")
    values = {
        key: param.check(name, key, given[key]) if key in given else param.default for key, param in declared.items()
    }
    return HumanSpec(name, tuple(sorted(values.items())))
