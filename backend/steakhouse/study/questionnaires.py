"""Questionnaire items and the ready-made sets a study can name.

An item is a numbered scale (Likert, or a slider such as the NASA-TLX 0–100 in steps of 5) or a
free-text field. Answers are validated against the items: a value on the scale and step, text
within its length, every required item present, no unknown item ids.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

ItemId = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]{0,63}$")]


class QuestionnaireItem(BaseModel):
    """One question shown after a trial."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: ItemId
    prompt: str = Field(min_length=1, max_length=500)
    kind: Literal["scale", "text"] = "scale"
    min: int = 1
    max: int = 7
    step: int = Field(default=1, ge=1)
    # Labels for the two ends of a scale, shown under its first and last point.
    anchors: tuple[str, str] | None = None
    required: bool = True
    max_length: int = Field(default=1000, ge=1, le=10_000)

    @model_validator(mode="after")
    def _scale_is_sane(self) -> QuestionnaireItem:
        if self.kind == "scale":
            if self.max <= self.min:
                raise ValueError(f"max ({self.max}) must be greater than min ({self.min})")
            if (self.max - self.min) % self.step:
                raise ValueError(f"step {self.step} does not divide the range {self.min}..{self.max}")
        return self

    def check(self, value: object) -> str | None:
        """Why `value` is not a valid answer to this item, or None when it is."""
        if self.kind == "text":
            if not isinstance(value, str):
                return "must be a string"
            if len(value) > self.max_length:
                return f"must be at most {self.max_length} characters"
            return None
        # bool is an int subclass; a checkbox value is not a scale point.
        if isinstance(value, bool) or not isinstance(value, int):
            return f"must be an integer from {self.min} to {self.max}"
        if not self.min <= value <= self.max:
            return f"must be from {self.min} to {self.max}, got {value}"
        if (value - self.min) % self.step:
            return f"must be a multiple of {self.step} steps from {self.min}, got {value}"
        return None


def _likert(item_id: str, prompt: str) -> QuestionnaireItem:
    return QuestionnaireItem(
        id=item_id,
        prompt=prompt,
        min=1,
        max=7,
        anchors=("Strongly disagree", "Strongly agree"),
    )


# The default after-trial set: teamwork items in the spirit of the paper's post-trial survey,
# worded about "the robot" so nothing in them hints at which condition a trial was.
LIKERT_DEFAULT: tuple[QuestionnaireItem, ...] = (
    _likert("teammate", "The robot was a good teammate."),
    _likert("understood_me", "The robot seemed to understand what I was doing."),
    _likert("predictable", "The robot's actions were predictable."),
    _likert("trust", "I trusted the robot to do its part."),
    _likert("fluent", "We worked together fluently."),
)


def _tlx(item_id: str, prompt: str, low: str, high: str) -> QuestionnaireItem:
    # Raw TLX: a 21-point scale, recorded 0..100 in steps of 5.
    return QuestionnaireItem(id=item_id, prompt=prompt, min=0, max=100, step=5, anchors=(low, high))


NASA_TLX: tuple[QuestionnaireItem, ...] = (
    _tlx("tlx_mental", "Mental demand: how mentally demanding was the task?", "Very low", "Very high"),
    _tlx("tlx_physical", "Physical demand: how physically demanding was the task?", "Very low", "Very high"),
    _tlx("tlx_temporal", "Temporal demand: how hurried or rushed was the pace of the task?", "Very low", "Very high"),
    _tlx(
        "tlx_performance",
        "Performance: how successful were you in accomplishing what you were asked to do?",
        "Perfect",
        "Failure",
    ),
    _tlx(
        "tlx_effort",
        "Effort: how hard did you have to work to accomplish your level of performance?",
        "Very low",
        "Very high",
    ),
    _tlx(
        "tlx_frustration",
        "Frustration: how insecure, discouraged, irritated, stressed and annoyed were you?",
        "Very low",
        "Very high",
    ),
)

PRESETS: dict[str, tuple[QuestionnaireItem, ...]] = {
    "likert": LIKERT_DEFAULT,
    "nasa_tlx": NASA_TLX,
    "likert+nasa_tlx": LIKERT_DEFAULT + NASA_TLX,
    "none": (),
}


def answer_problems(items: tuple[QuestionnaireItem, ...], answers: dict[str, object]) -> dict[str, str]:
    """Item id -> what is wrong with its answer; empty when the answers are valid."""
    by_id = {item.id: item for item in items}
    problems: dict[str, str] = {}
    for key in answers:
        if key not in by_id:
            problems[key] = "unknown item"
    for item in items:
        if item.id not in answers or answers[item.id] is None:
            if item.required:
                problems[item.id] = "required"
            continue
        reason = item.check(answers[item.id])
        if reason:
            problems[item.id] = reason
    return problems
