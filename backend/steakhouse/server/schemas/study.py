"""The public face of a study (before entry): texts only, no design details."""

from __future__ import annotations

from pydantic import BaseModel


class StudyPublic(BaseModel):
    slug: str
    title: str
    consent: str
    instructions: str
    trials_total: int
