"""`steakhouse power --study SLUG --n N [N …] --sims K [--alpha A] [--json]`, and who plays:
`[--human NAME [--human-param K=V]] [--population TRAIT=MEAN:SD ...] [--planner-response TRAIT=SD ...]`.

The power of each effect of the study's repeated-measures ANOVA (planner, layout, planner ×
layout, and the simple effects) on its dependent variables, at each n, from K simulated studies,
counted in the direction the study states (`[hypotheses]`, by default the paper's). No server: a
pool of simulated participants, each with its own traits drawn once from the population and its
own response to the planner, plays every condition as engine episodes (bots/power.py); simulated
studies draw their participants from the pool, and the interval carries the pool's sampling
error (analysis/power.py; both docstrings say how). The output starts with the human model and
population used and the intra-class correlation they produce. This is power under the model of
the human, not under people; the output says so.

`--noise X` (kept from before the human models): random picks, `--human epsilon --population
epsilon=X:X/2`.

Exit codes: 0 done; 1 the study cannot be simulated; 2 bad usage.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from steakhouse.cli.experiments.common import add_human_options, add_scheduler_option, positive_int

if TYPE_CHECKING:
    from steakhouse.agents.humans import Population, Trait
    from steakhouse.analysis.power import Direction
    from steakhouse.bots.power import PowerDesign
    from steakhouse.study.config import StudyConfig


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "power",
        help="power of the study's ANOVA effects at each n, by simulated studies of simulated participants",
        description=(
            "Power of each effect of the study's ANOVA at each n, in the direction the study states, from K "
            "simulated studies of simulated participants who differ (power under the model of the human, "
            "not under people)."
        ),
    )
    parser.add_argument("--study", required=True, help="study slug")
    parser.add_argument("--n", type=int, nargs="+", required=True, metavar="N", help="participants per study")
    parser.add_argument("--sims", type=int, required=True, metavar="K", help="simulated studies per n")
    parser.add_argument("--alpha", type=float, default=0.05, help="significance level (default 0.05)")
    add_human_options(parser)
    parser.add_argument(
        "--population",
        action="append",
        default=[],
        metavar="TRAIT=MEAN:SD",
        help="a trait of the human model drawn per participant (repeatable; default: the built-in population)",
    )
    parser.add_argument(
        "--planner-response",
        action="append",
        default=[],
        metavar="TRAIT=SD",
        help="a participant's own response to the planner: TRAIT moves by ±r/2, r ~ N(0, SD) (repeatable)",
    )
    parser.add_argument("--noise", type=float, default=None, help="random picks: --human epsilon around this mean")
    parser.add_argument(
        "--pool", type=int, default=100, help="simulated participants in the pool (default 100; at least the largest n)"
    )
    parser.add_argument(
        "--replicates", type=int, default=20, help="bootstrap replicates of the pool for its error (default 20)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the pool and the resampling (default 0)")
    parser.add_argument(
        "--workers", type=positive_int, default=None, help="local processes, a Dask cluster (default: every core)"
    )
    add_scheduler_option(parser)
    parser.add_argument("--studies-dir", type=Path, default=None, help="study configs (default the repo's studies/)")
    parser.add_argument("--json", action="store_true", help="JSON on stdout")
    parser.set_defaults(func=run)


def _traits(texts: list[str], *, sd_only: bool) -> tuple[Trait, ...]:
    from steakhouse.agents.humans import Trait

    traits = []
    for text in texts:
        key, sep, value = text.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"expected TRAIT={'SD' if sd_only else 'MEAN:SD'}, got {text!r}")
        try:
            sd = float(value)
        except ValueError:
            raise ValueError(f"expected TRAIT=SD with a number, got {text!r}") from None
        traits.append(Trait(key.strip(), 0.0, sd))
    return tuple(traits)


def people_of(args: argparse.Namespace) -> tuple[Population, tuple[Trait, ...]]:
    """The population and planner response the options ask for (ValueError if malformed)."""
    from steakhouse.agents.humans import Population, Trait, parse_population
    from steakhouse.bots.power import DEFAULT_POPULATION, DEFAULT_RESPONSE

    response = _traits(args.planner_response, sd_only=True)
    if args.noise is not None:
        if not 0 <= args.noise <= 1:
            raise ValueError("--noise must be in [0, 1]")
        if args.human != "greedy" or args.population:
            raise ValueError("--noise is short for --human epsilon --population epsilon=X:X/2; give one or the other")
        return Population("epsilon", (Trait("epsilon", args.noise, args.noise / 2),)), response
    if args.human == "greedy" and not args.human_param and not args.population:
        return DEFAULT_POPULATION, response if args.planner_response else DEFAULT_RESPONSE
    fixed = []
    for key, value in args.human_param:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ValueError(f"--human-param {key}={value!r}: power draws numbers; give a number")
        fixed.append(f"{key}={value}:0")
    drawn = parse_population(args.human, [*fixed, *args.population])
    return drawn, response


def design_of(config: StudyConfig, population: Population, response: tuple[Trait, ...]) -> PowerDesign:
    """The study's measured conditions with their trial parameters, as the server would run them."""
    from steakhouse.bots.power import Condition, PowerDesign, trial_ticks
    from steakhouse.domain.layout import resolve_layout

    conditions = []
    for cond in config.conditions:
        layout = resolve_layout(cond.layout)
        params = config.planner_params(cond.planner)
        ticks = trial_ticks(config.horizon or layout.horizon, config.time_limit_s, config.tick_hz)
        conditions.append(Condition(cond.planner, layout, tuple(sorted(params.items())), ticks))
    return PowerDesign(
        config.slug,
        tuple(conditions),
        config.fov_degrees,
        config.kb_delay,
        population,
        response,
        config.hypotheses.lower,
    )


def direction_of(config: StudyConfig) -> Direction | None:
    """The study's hypotheses, or None when its planners are not the ones they name."""
    from steakhouse.analysis.power import Direction
    from steakhouse.domain.layout import resolve_layout

    h = config.hypotheses
    if {h.lower, h.than} - set(config.factors.planner):
        return None
    larger_in = h.larger_in
    if larger_in is None:
        shaped = [name for name in config.factors.layout if resolve_layout(name).family == "u_shaped"]
        larger_in = shaped[0] if len(shaped) == 1 else None
    return Direction(h.lower, h.than, h.dvs, larger_in)


def _problem(message: str, code: int) -> int:
    print(f"steakhouse power: {message}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from steakhouse.analysis.power import CAVEAT, format_power_table, simulate_power
    from steakhouse.bots.power import as_pool, build_pool
    from steakhouse.cli.experiments.common import progress_bar
    from steakhouse.cli.study_source import find_study
    from steakhouse.domain.seeding import make_rng
    from steakhouse.server.services.analysis import DEFAULT_DVS, DEFAULT_WITHIN
    from steakhouse.study.errors import StudyError

    if args.sims < 1 or any(n < 2 for n in args.n):
        return _problem("--sims must be >= 1 and every --n >= 2", 2)
    if not 0 < args.alpha < 1 or args.seed < 0 or args.replicates < 1:
        return _problem("--alpha in (0, 1), --seed >= 0, --replicates >= 1", 2)
    if args.pool < max(args.n):
        return _problem(f"--pool ({args.pool}) must be at least the largest --n ({max(args.n)})", 2)
    try:
        population, response = people_of(args)
        config = find_study(args.study, args.studies_dir)
        design = design_of(config, population, response)
    except StudyError as exc:
        return _problem("; ".join(exc.problems), 1)
    except (KeyError, ValueError) as exc:
        return _problem(str(exc), 2 if "--" in str(exc) or "trait" in str(exc) else 1)
    direction = direction_of(config)
    workers = args.workers or os.cpu_count() or 1
    ns = sorted(set(args.n))
    start = time.perf_counter()
    episodes = args.pool * len(design.conditions)
    try:
        with progress_bar(episodes) as bar:
            people = build_pool(
                design, size=args.pool, seed=args.seed, workers=workers, scheduler=args.scheduler, progress=bar
            )
    except ValueError as exc:
        return _problem(str(exc), 1)
    played = time.perf_counter() - start
    with progress_bar(args.sims * len(ns), unit="study") as bar:
        result = simulate_power(
            as_pool(people),
            DEFAULT_WITHIN,
            DEFAULT_DVS,
            ns,
            sims=args.sims,
            alpha=args.alpha,
            rng=make_rng(args.seed, "episode", 1),
            direction=direction,
            replicates=args.replicates,
            progress=(lambda: bar(None)) if bar else None,
        )
    total = time.perf_counter() - start
    who = design.describe()
    timing = (
        f"{episodes} episodes ({args.pool} participants × {len(design.conditions)} conditions) in {played:.1f} s "
        f"on {workers} processes; {args.sims * len(ns)} simulated studies; {total:.1f} s in all"
    )
    if args.json:
        body = result.to_json_dict()
        body.update({"study": design.study, **who, "pool": args.pool, "seconds": round(total, 1), "note": CAVEAT})
        print(json.dumps(body, indent=2))
    else:
        print(f"Power of {design.study} by simulation (alpha = {args.alpha}, {args.sims} studies per n).")
        print(f"Participants: {_who_line(who)}; a pool of {args.pool}.")
        iccs = ", ".join(f"{dv} {'n/a' if v is None else f'{v:.2f}'}" for dv, v in result.icc.items())
        print(f"Intra-class correlation the model produces (cell-centred, ICC(1)): {iccs}.")
        if direction is None:
            print("The study's [hypotheses] do not name its planners: every effect is counted two-sided.")
        print(CAVEAT)
        print()
        print(format_power_table(result))
        print(
            f"\n95 % intervals carry the pool's sampling error ({result.replicates} bootstrap replicates of the pool); "
            f"they are {result.mean_widening():.2f}x as wide as the Monte Carlo (Wilson) intervals alone, on average."
        )
        if any(result.failed.values()):
            print(f"Studies the ANOVA could not analyse (counted as not finding any effect): {result.failed}")
    print(timing, file=sys.stderr)
    return 0


def _who_line(who: dict[str, Any]) -> str:
    population: dict[str, dict[str, float]] = who.get("population") or {}
    traits = ", ".join(f"{k} ~ N({v['mean']:g}, {v['sd']:g})" for k, v in population.items())
    response = dict(who.get("planner_response") or {})
    planner = response.pop("planner", "?")
    answers = ", ".join(f"{k} ± r/2, r ~ N(0, {v['sd']:g})" for k, v in response.items())
    line = f"human {who.get('human')}" + (f" with {traits}" if traits else "")
    return line + (f"; response to {planner}: {answers}" if answers else "; no participant-specific planner response")
