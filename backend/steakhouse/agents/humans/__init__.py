"""Simulated humans that are not the robot's model of the human.

The environment-side person of an episode, chosen by name; the robot's own model of the human
(agents/human_model.GreedyHuman inside belief.py and the planners' rollouts) never changes. Every
model is the greedy human of the original study with one way of departing from it, one module
each, documented there:

=============  ===================  ==========================================================
name           parameters           the human ...
=============  ===================  ==========================================================
greedy         (none)               of the original study (human_model.py): the default
boltzmann      tau = 0.5            picks subtasks ∝ exp(value / tau) at choice points
epsilon        epsilon = 0.1        takes a random available subtask with probability epsilon
mismatch       fov_degrees = 90,    perceives with its own FOV width and KB delay while the robot
               kb_delay = robot's   models the run's (120 degrees, 3 ticks by default)
forgetful      forget_after = 20    lets KB entries unrefreshed for that many ticks go "unknown"
slow           k = 2                acts only every k-th tick
=============  ===================  ==========================================================

Each model reduces to greedy, bit for bit, at tau = 0, epsilon = 0, the robot's FOV and delay,
forget_after = inf, k = 1.

API::

    from steakhouse.agents.humans import make_human, HumanSpec, Population, parse_population

    spec = make_human("boltzmann", {"tau": 0.5})   # validated; ValueError with a did-you-mean
    spec.name, spec.params_dict, spec.label, spec.describe()
    human = spec.build(kitchen)                    # kitchen: the robot's (agents.context.kitchen)
    mind = human.initial(state)
    action, mind = human.act(mind, state, rng)     # rng: the tick's seeded "human" stream
    # after the engine step: the KB update uses human.kitchen.knowledge (its own perception),
    # e.g. sim.tick.advance(human.kitchen, state, mind.kb, ...), then mind = replace(mind, kb=...)

    pop = parse_population("epsilon", ["epsilon=0.2:0.1"])   # TRAIT=MEAN:SD, cut to the valid range
    participant = pop.draw(rng)                    # a HumanSpec: draw once per participant, keep it

`HumanSpec` is frozen, hashable and picklable (RunConfig.human, a worker's job). `human_names()`
lists the models, `model_params(name)` their parameters (`Param`: kind, bounds, default, help).
"""

from steakhouse.agents.humans.base import Param, SimulatedHuman
from steakhouse.agents.humans.population import Population, Trait, parse_population
from steakhouse.agents.humans.registry import GREEDY, HumanSpec, human_names, make_human, model_params

__all__ = [
    "GREEDY",
    "HumanSpec",
    "Param",
    "Population",
    "SimulatedHuman",
    "Trait",
    "human_names",
    "make_human",
    "model_params",
    "parse_population",
]
