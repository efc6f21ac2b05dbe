"""Participant-facing bodies. Blinding: none of these has a planner field."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StringConstraints

from steakhouse.server.schemas.text import FreeText, Line
from steakhouse.server.schemas.types import JsonInt
from steakhouse.server.services.enrollment import IDENTITY_KEYS

ExternalKey = Annotated[str, StringConstraints(pattern=r"^[A-Za-z][A-Za-z0-9_]{0,63}$")]
# Not blank: surrounding blanks are stripped, and what is left must still hold a character.
ExternalValue = Annotated[Line, StringConstraints(min_length=1, max_length=128, strip_whitespace=True, pattern=r"\S")]


def _has_identity(ids: dict[str, str]) -> dict[str, str]:
    if not any(ids.get(key) for key in IDENTITY_KEYS):
        raise ValueError(f"needs one of: {', '.join(IDENTITY_KEYS)}")
    return ids


# Keys by pattern (`patternProperties`, no other keys), at most 16, one identifying key required
# (`anyOf` of `required`): the schema admits what enrollment accepts.
ExternalIds = Annotated[
    dict[ExternalKey, ExternalValue],
    Field(
        max_length=16,
        json_schema_extra={"additionalProperties": False, "anyOf": [{"required": [key]} for key in IDENTITY_KEYS]},
    ),
    AfterValidator(_has_identity),
]


class EntryCreate(BaseModel):
    """Recruitment ids from the entry URL: PROLIFIC_PID (and STUDY_ID, SESSION_ID) or a
    generic `participant`. The identifying one resumes the same participant on re-entry."""

    model_config = ConfigDict(extra="forbid")

    external_ids: ExternalIds


class TrialPublic(BaseModel):
    trial_id: str
    position: int
    practice: bool
    layout: str
    # top_down | first_person: which renderer the game page uses (the frames are the same).
    view: str = "top_down"


class TrialStatusPublic(TrialPublic):
    status: str
    questionnaire: Literal["none", "pending", "done"]


class EntryPublic(BaseModel):
    participant_id: str
    token: str
    resumed: bool
    trials: list[TrialPublic]


class NextStep(BaseModel):
    step: Literal["consent", "trial", "questionnaire", "complete"]
    trial_id: str | None = None


class StudyTexts(BaseModel):
    slug: str
    title: str
    consent: str
    instructions: str


class ProgressPublic(BaseModel):
    participant_id: str
    study: StudyTexts
    status: str
    consented: bool
    next: NextStep
    trials_done: int
    trials_total: int
    trials: list[TrialStatusPublic]
    completion_code: str | None = None
    redirect_url: str | None = None


class QuestionnaireItemPublic(BaseModel):
    id: str
    prompt: str
    kind: Literal["scale", "text"]
    min: int
    max: int
    step: int
    anchors: tuple[str, str] | None
    required: bool
    max_length: int


class TrialDetailPublic(TrialStatusPublic):
    """What the game page needs before it opens the websocket."""

    tick_hz: float
    fov_degrees: float
    # First person: draw objects last seen on tiles now out of view, as remembered.
    remember_seen: bool = False
    horizon: int | None
    time_limit_s: float | None
    questionnaire_items: list[QuestionnaireItemPublic]
    # The ready step's time-out (0: none, the round starts on connect) and the end-of-round summary.
    ready_timeout_s: float = 0.0
    round_summary: bool = True


# A text answer is never refused for a control character: it is escaped (schemas/text.py).
AnswerValue = int | FreeText | None


class AnswersCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    answers: dict[Line, AnswerValue] = Field(max_length=200)


class AnswersPublic(BaseModel):
    trial_id: str
    answers: dict[str, int | float | str]
    created: bool
    next: NextStep


class CheckCreate(BaseModel):
    """What the participant's browser measured before consent (the user agent comes from the
    request's own header). Small by design: a handful of numbers."""

    model_config = ConfigDict(extra="forbid")

    external_ids: ExternalIds
    window_width: JsonInt = Field(ge=0, le=100_000)
    window_height: JsonInt = Field(ge=0, le=100_000)
    # Round trips of the check socket's pings, in ms; empty when it could not connect.
    rtt_ms: list[Annotated[float, Field(ge=0, le=600_000)]] = Field(max_length=20)
    webgl: bool | None = None
    touch_only: bool = False


class CheckFailurePublic(BaseModel):
    code: Literal["window_size", "round_trip", "webgl", "device"]
    message: str
    fix: str


class CheckResultPublic(BaseModel):
    """Passed: `entry` is the enrolment (as POST .../participants gives it). Failed: `reasons`
    says why and how to fix it; the participant holds no order and may check again."""

    passed: bool
    reasons: list[CheckFailurePublic]
    rtt_ms: float | None = Field(description="median round trip of the pings")
    window_width: int
    window_height: int
    ua_family: str
    entry: EntryPublic | None = None
