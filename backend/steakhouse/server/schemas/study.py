"""The public face of a study (before entry): texts only, no design details."""

from __future__ import annotations

from pydantic import BaseModel, Field


class RequirementsPublic(BaseModel):
    """What the browser check before consent asks for (study config `[requirements]`)."""

    check: bool
    min_window_width: int
    min_window_height: int
    max_round_trip_ms: float
    pings: int
    webgl: bool = Field(description="WebGL is needed (the study shows a first-person view)")
    desktop_only: bool


class StudyPublic(BaseModel):
    slug: str
    title: str
    consent: str
    instructions: str
    trials_total: int
    requirements: RequirementsPublic
