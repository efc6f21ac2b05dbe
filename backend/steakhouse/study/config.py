"""The study config: a TOML file in `studies/`, validated by pydantic.

Unknown keys are errors (a misspelt `kb_dealy` must not silently fall back to a default). Errors
name the file and the dotted field, e.g. ``studies/x.toml: factors.layout: ...``.

Shape (see `studies/paper_2x2.toml` for a full example)::

    slug, title, consent, instructions          # texts shown to the participant
    counterbalance = "latin_square"              # or "permutations"
    trials_per_condition, tick_hz, fov_degrees, kb_delay, horizon, time_limit_s,
    disconnect_grace_s, session_timeout_minutes
    ready_timeout_s, round_summary               # the ready step and the end-of-round summary
    [practice]       layout, planner, horizon, time_limit_s, questionnaire
    view = "top_down" | "first_person", remember_seen   # the participant's view (one for all)
    [factors]        planner = [...], layout = [...], view = [...]   # the within-subject factors
    [between]        view = [...]                 # or the view as a between-subject factor
    [planners.NAME]  scalar parameters of that planner level
    [questionnaire]  preset ("likert" | "nasa_tlx" | "likert+nasa_tlx" | "none"), items = [...]
    [completion]     code, redirect_url
    [requirements]   check, min_window_width, min_window_height, max_round_trip_ms, pings,
                     webgl ("auto" | "required" | "not_required"), desktop_only
    [hypotheses]     lower, than, dvs, larger_in   # the directions `steakhouse power` counts
"""

from __future__ import annotations

import difflib
import hashlib
import json
import tomllib
from collections import Counter
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    AnyHttpUrl,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import ErrorDetails

from steakhouse.study.errors import StudyError
from steakhouse.study.questionnaires import PRESETS, QuestionnaireItem

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]{0,63}$")]
Scalar = bool | int | float | str
# How the participant sees the kitchen: the paper's masked map, or the same masked frames drawn
# in 3D from the human's eyes.
View = Literal["top_down", "first_person"]
DEFAULT_VIEW: View = "top_down"


def _no_repeats(levels: tuple[str, ...] | None) -> tuple[str, ...] | None:
    given = levels or ()
    dupes = sorted({lv for lv in given if given.count(lv) > 1})
    if dupes:
        raise ValueError(f"levels must be unique, repeated: {', '.join(dupes)}")
    return levels


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Practice(_Strict):
    """The practice trial played before the measured ones (never analysed as a condition)."""

    layout: Name
    planner: Name = "greedy"
    horizon: int | None = Field(default=None, ge=1, le=100_000)
    time_limit_s: float | None = Field(default=None, gt=0)
    questionnaire: bool = False
    # None: the view of the participant's first measured trial.
    view: View | None = None


class Factors(_Strict):
    """The within-subject factors; every participant plays every planner x layout (x view) cell."""

    planner: tuple[Name, ...] = Field(min_length=1)
    layout: tuple[Name, ...] = Field(min_length=1)
    view: tuple[View, ...] | None = Field(default=None, min_length=1)

    _unique = field_validator("planner", "layout", "view")(_no_repeats)


class Between(_Strict):
    """Between-subject factors: each participant is assigned one level for all their trials."""

    view: tuple[View, ...] = Field(min_length=1)

    _unique = field_validator("view")(_no_repeats)


class Questionnaire(_Strict):
    """After-trial items: a ready-made preset followed by the study's own items."""

    preset: Literal["likert", "nasa_tlx", "likert+nasa_tlx", "none"] = "likert"
    items: tuple[QuestionnaireItem, ...] = ()

    @property
    def all_items(self) -> tuple[QuestionnaireItem, ...]:
        return PRESETS[self.preset] + self.items

    @model_validator(mode="after")
    def _ids_unique(self) -> Questionnaire:
        # Counted once (a list.count per item was quadratic: 10 s for a 15,000-item upload).
        dupes = sorted(i for i, n in Counter(item.id for item in self.all_items).items() if n > 1)
        if dupes:
            raise ValueError(f"item ids must be unique (also against the preset): {', '.join(dupes)}")
        return self


class Completion(_Strict):
    """What a finished participant gets: the recruitment platform's code and where to go."""

    code: str = Field(pattern=r"^[A-Za-z0-9_-]{4,64}$")
    redirect_url: AnyHttpUrl | None = None


class Hypotheses(_Strict):
    """The directions the study predicts, which `steakhouse power` counts (a result in the other
    direction is not a success). Default, the paper's: the FOV-aware planner lower than the
    baseline on the KB gap and on interruptions, and that effect larger in the ∩-shaped kitchen
    (`larger_in`: None picks the study's u_shaped layout, if it has exactly one)."""

    lower: Name = "fov_aware"  # the planner level predicted lower on every DV in `dvs`
    than: Name = "baseline"
    dvs: tuple[Name, ...] = Field(default=("kb_gap_mean", "interruptions"), min_length=1)
    larger_in: Name | None = None  # the layout where the planner effect is predicted larger

    @model_validator(mode="after")
    def _two_planners(self) -> Hypotheses:
        if self.lower == self.than:
            raise ValueError(f"lower and than must be different planners, got {self.lower!r} twice")
        return self


class Requirements(_Strict):
    """What the participant's browser and connection must offer, checked before consent.

    The defaults fit the participant page at phone size (portrait) and up, and a connection
    that answers well within one tick at the default 4 Hz. `webgl = "auto"` asks for WebGL only
    when the study shows a first-person view.
    """

    check: bool = True
    min_window_width: int = Field(default=360, ge=200, le=4000)
    min_window_height: int = Field(default=540, ge=200, le=4000)
    max_round_trip_ms: float = Field(default=250.0, gt=0, le=10_000)
    # Pings over the check websocket; the median of their round trips is what is compared.
    pings: int = Field(default=10, ge=3, le=20)
    webgl: Literal["auto", "required", "not_required"] = "auto"
    # Phones and tablets (a coarse pointer only) get a polite page instead of the study.
    desktop_only: bool = False


class StudyConfig(_Strict):
    slug: Name
    title: str = Field(min_length=1, max_length=200)
    consent: str = Field(min_length=1)
    instructions: str = Field(min_length=1)
    counterbalance: Literal["latin_square", "permutations"] = "latin_square"
    trials_per_condition: int = Field(default=1, ge=1, le=20)
    # Game steps per second of every trial (`steakhouse serve --tick-hz` overrides it).
    tick_hz: float = Field(default=4.0, gt=0, le=60)
    # The human's field of view, centred on their facing: the masked frame, the KB, the measures.
    fov_degrees: float = Field(default=120.0, gt=0, le=360)
    # The view of every trial, unless `factors.view` or `between.view` makes it a factor.
    view: View | None = None
    # First person only: draw objects last seen on tiles now out of view, dimmed, as remembered.
    remember_seen: bool = False
    # Ticks an object must stay in view before the human's KB takes its new status (the paper's
    # acknowledgement delay). At least 1: the status seen at a tick is known after that tick, as
    # the engine, the planners and the model participants all count it.
    kb_delay: int = Field(default=3, ge=1, le=100)
    # None: each layout's own horizon (from its TOML file).
    horizon: int | None = Field(default=None, ge=1, le=100_000)
    time_limit_s: float | None = Field(default=None, gt=0)
    disconnect_grace_s: float = Field(default=60.0, ge=0)
    # The ready step before each round: the round's clock starts when the participant presses
    # Start, or after this many seconds without them; 0 = no ready step (it starts on connect).
    # Off unless the study sets it (the shipped studies do): a client that does not know the
    # step (a script, an older bot) would otherwise sit out the time-out before every round.
    ready_timeout_s: float = Field(default=0.0, ge=0, le=3600)
    # The end-of-round summary ("3 of 4 orders delivered in 180 steps"); false goes straight on.
    round_summary: bool = True
    # An unfinished session idle this long is abandoned: it stops holding a counterbalancing slot.
    session_timeout_minutes: float = Field(default=60.0, gt=0)
    practice: Practice | None = None
    factors: Factors
    between: Between | None = None
    planners: dict[Name, dict[Name, Scalar]] = Field(default_factory=dict)
    questionnaire: Questionnaire = Questionnaire()
    completion: Completion
    requirements: Requirements = Requirements()
    hypotheses: Hypotheses = Hypotheses()

    @model_validator(mode="after")
    def _planner_tables_match_levels(self) -> StudyConfig:
        used = set(self.factors.planner) | ({self.practice.planner} if self.practice else set())
        stray = sorted(set(self.planners) - used)
        if stray:
            raise ValueError(
                f"[planners.{stray[0]}] is not a planner level or the practice planner "
                f"(levels: {', '.join(self.factors.planner)})"
            )
        return self

    @model_validator(mode="after")
    def _hypotheses_name_levels(self) -> StudyConfig:
        h = self.hypotheses
        if h == Hypotheses():
            return self  # the paper's default; `power` counts two-sided when it does not fit
        for key, planner in (("lower", h.lower), ("than", h.than)):
            if planner not in self.factors.planner:
                raise ValueError(
                    f"hypotheses.{key}: {planner!r} is not a planner level ({', '.join(self.factors.planner)})"
                )
        if h.larger_in is not None and h.larger_in not in self.factors.layout:
            raise ValueError(
                f"hypotheses.larger_in: {h.larger_in!r} is not a layout level ({', '.join(self.factors.layout)})"
            )
        return self

    @model_validator(mode="after")
    def _one_view_setting(self) -> StudyConfig:
        given = [
            name
            for name, value in (
                ("view", self.view),
                ("factors.view", self.factors.view),
                ("between.view", self.between.view if self.between else None),
            )
            if value is not None
        ]
        if len(given) > 1:
            raise ValueError(f"the view is set twice ({' and '.join(given)}): give one of them")
        return self

    @property
    def view_factor(self) -> Literal["within", "between"] | None:
        """How the view varies: None when one view is used for the whole study."""
        if self.factors.view is not None:
            return "within"
        return "between" if self.between is not None else None

    @property
    def conditions(self) -> tuple[Condition, ...]:
        """Every within-subject cell, planner-major, in the order the file lists them.

        A between-subject view is not part of a condition here: `counterbalance.condition_orders`
        gives each order once per level.
        """
        views: tuple[str | None, ...] = self.factors.view or (None,)
        return tuple(Condition(p, lay, v) for p, lay, v in product(self.factors.planner, self.factors.layout, views))

    def view_of(self, condition: Condition) -> str:
        return condition.view or self.view or DEFAULT_VIEW

    def planner_params(self, planner: str) -> dict[str, Scalar]:
        return dict(self.planners.get(planner, {}))

    def canonical_json(self) -> str:
        """A stable serialisation: equal configs give equal text, whatever the TOML formatting."""
        # [hypotheses] only when it is not the default: it came later, and a study that does not
        # set it keeps the hash (the version) it had.
        exclude = None if self.hypotheses != Hypotheses() else {"hypotheses"}
        return json.dumps(self.model_dump(mode="json", exclude=exclude), sort_keys=True, separators=(",", ":"))

    def config_hash(self) -> str:
        return hashlib.sha256(self.canonical_json().encode()).hexdigest()


@dataclass(frozen=True, slots=True)
class Condition:
    planner: str
    layout: str
    # Set only when the view is a factor (then it is part of the label and the order key); None:
    # the study's one view, and labels stay `planner/layout` as before the view existed.
    view: str | None = None

    @property
    def label(self) -> str:
        base = f"{self.planner}/{self.layout}"
        return base if self.view is None else f"{base}/{self.view}"


def _loc(loc: tuple[int | str, ...]) -> str:
    parts: list[str] = []
    for part in loc:
        if isinstance(part, int):
            parts.append(f"[{part}]")
        else:
            parts.append(("." if parts else "") + str(part))
    return "".join(parts) or "(top level)"


def _known_keys() -> list[str]:
    models: list[type[BaseModel]] = [
        StudyConfig,
        Practice,
        Factors,
        Between,
        Questionnaire,
        Completion,
        Requirements,
        Hypotheses,
    ]
    models.append(QuestionnaireItem)
    return sorted({name for model in models for name in model.model_fields})


def _describe(err: ErrorDetails) -> str:
    # Model validators report under the model's own location; function names are noise.
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-")))
    if err["type"] == "extra_forbidden":
        close = difflib.get_close_matches(str(loc[-1]), _known_keys(), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return f"{_loc(loc)}: unknown key{hint}"
    if err["type"] == "missing":
        return f"{_loc(loc)}: required key is missing"
    msg = err["msg"].removeprefix("Value error, ")
    return f"{_loc(loc)}: {msg}"


def parse_study(data: dict, *, source: str = "<study>") -> StudyConfig:
    """Validate already-parsed TOML data; raises StudyError naming `source` and each field."""
    try:
        return StudyConfig.model_validate(data)
    except ValidationError as exc:
        raise StudyError([f"{source}: {_describe(e)}" for e in exc.errors()]) from None


def parse_study_text(text: str, *, source: str = "<study>") -> StudyConfig:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError([f"{source}: not valid TOML: {exc}"]) from None
    return parse_study(data, source=source)


def load_study(path: Path | str) -> StudyConfig:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyError([f"{path}: cannot read: {exc.strerror or exc}"]) from None
    return parse_study_text(text, source=str(path))
