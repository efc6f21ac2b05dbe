"""Admin API bodies: the full picture, planners included."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic.json_schema import SkipJsonSchema

from steakhouse.server.schemas.text import JsonObject, Multiline


class StudySummary(BaseModel):
    slug: str
    title: str
    version: int
    config_hash: str
    origin: str
    created_at: datetime
    participants: int
    screened_out: int = Field(description="participants who failed the browser check (no order held)")
    warnings: list[str]


class StudyVersionInfo(BaseModel):
    version: int
    config_hash: str
    origin: str
    created_at: datetime
    participants: int


class StudyDetail(StudySummary):
    config: dict[str, Any]
    source_text: str | None
    orders: list[list[str]]
    versions: list[StudyVersionInfo]


class StudyPut(BaseModel):
    """A config to load or replace: TOML text (as in studies/), or the same as a JSON object."""

    # The schema says "exactly one of": `oneOf` the two `required`, neither nullable.
    model_config = ConfigDict(
        extra="forbid", json_schema_extra={"oneOf": [{"required": ["toml"]}, {"required": ["config"]}]}
    )

    toml: Annotated[Multiline, Field(max_length=1_000_000)] | SkipJsonSchema[None] = None
    config: JsonObject | SkipJsonSchema[None] = None

    @model_validator(mode="after")
    def _one_of(self) -> StudyPut:
        if (self.toml is None) == (self.config is None):
            raise ValueError("give exactly one of 'toml' or 'config'")
        return self


class StudyPutResult(BaseModel):
    slug: str
    version: int
    created: bool
    changed: bool
    warnings: list[str]


class TrialAdmin(BaseModel):
    trial_id: str
    position: int
    practice: bool
    planner: str
    planner_params: dict[str, Any]
    layout: str
    view: str
    seed: int
    status: str
    started_at: datetime | None
    ended_at: datetime | None
    last_tick: int | None
    metrics: dict[str, Any] | None
    questionnaire: dict[str, int | float | str]


class StationTimings(BaseModel):
    cook_time: int = Field(description="ticks a steak cooks on a grill")
    chop_time: int = Field(description="chops to turn an onion into garnish")
    wash_time: int = Field(description="rinses to clean a dirty plate")


class TrialStart(BaseModel):
    """The trial before its first tick, from the engine (the dashboard never rebuilds it)."""

    state: dict[str, Any] = Field(description="the initial world state (WorldState.to_dict)")
    truth: dict[str, str] = Field(description="the world's status of each KB variable at the start")
    kb: dict[str, str] = Field(description="the human's KB at the start (perception/knowledge.py)")
    timings: StationTimings
    fov: list[tuple[int, int]] = Field(default_factory=list, description="tiles [x, y] in the human's FOV at the start")


class TrialDetail(TrialAdmin):
    start: TrialStart
    fov_degrees: float = Field(description="the study's FOV: the participant's cone and camera")
    remember_seen: bool = Field(description="first person: last-seen tiles drawn, dimmed")


class ParticipantAdmin(BaseModel):
    participant_id: str
    external_ids: dict[str, str]
    status: str
    study_version: int
    order_index: int | None = Field(description="null while screened out")
    order: list[str]
    created_at: datetime
    last_active_at: datetime
    consented_at: datetime | None
    completed_at: datetime | None
    excluded: bool
    exclusion_reason: str | None
    check_result: str | None = Field(description="latest browser check: passed | failed | null")
    check_reason: str | None
    check_rtt_ms: float | None
    trials_done: int
    trials_total: int
    trials: list[TrialAdmin]


class OrderFill(BaseModel):
    order_index: int
    order: list[str]
    completed: int
    in_progress: int
    abandoned: int
    excluded: int
    counted: int = Field(description="completed + in_progress: what assignment balances")


class CounterbalanceFill(BaseModel):
    study: str
    version: int
    scheme: str
    orders: list[OrderFill]
    spread: int = Field(description="max - min of counted over orders")


class ExclusionCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    reason: Multiline = Field(min_length=1, max_length=2000)


class EventPublic(BaseModel):
    tick: int
    payload: dict[str, Any]
    created_at: datetime
    truth: dict[str, str] | None = Field(
        default=None, description="the world's status of each KB variable after this tick (null: no state stored)"
    )


class EventPage(BaseModel):
    trial_id: str
    events: list[EventPublic]
    next_after_tick: int | None = Field(description="pass as after_tick for the next page")


class LayoutAdmin(BaseModel):
    """A kitchen as the dashboard draws it (Layout.to_dict: the grid keeps the starts 1 and 2)."""

    name: str
    family: str
    description: str
    width: int
    height: int
    grid: list[str]
    orders: int
    cook_time: int
    chop_time: int
    wash_time: int
    horizon: int
    sim_set: bool
