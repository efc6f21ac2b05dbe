"""The browser check before consent, server side: judge the figures, then enrol or screen out.

The browser measures (window size, round trips over `/ws/check`, WebGL, touch-only) and posts
the figures; the study's `[requirements]` decide. A pass enrols (or resumes) the participant and
stores the figures with them; a failure records a screened-out participant who holds no
counterbalancing order, so the next participant to pass gets the order this one would have had.
"""

from __future__ import annotations

import re
from collections.abc import Collection
from dataclasses import dataclass

from sqlalchemy.orm import Session

from steakhouse.server.schemas.participant import CheckCreate
from steakhouse.server.services.catalog import config_of
from steakhouse.server.services.enrollment import Enrollment, StudyNotFound, enroll, screen_out
from steakhouse.store import studies as study_store
from steakhouse.store.participants import CheckRecord
from steakhouse.study.config import StudyConfig
from steakhouse.study.screening import Failure, Figures, evaluate, needs_webgl, reason_text

# Browser families by user agent token, most specific first: Edge, Opera and Samsung Internet
# also say "Chrome", Chrome also says "Safari".
_FAMILIES: tuple[tuple[str, re.Pattern[str]], ...] = (
    ("Edge", re.compile(r"\bEdg(?:e|A|iOS)?/")),
    ("Opera", re.compile(r"\b(?:OPR|Opera)/")),
    ("Samsung Internet", re.compile(r"\bSamsungBrowser/")),
    ("Firefox", re.compile(r"\b(?:Firefox|FxiOS)/")),
    ("Chrome Headless", re.compile(r"\bHeadlessChrome/")),
    ("Chrome", re.compile(r"\b(?:Chrome|CriOS)/")),
    ("Chromium", re.compile(r"\bChromium/")),
    ("Safari", re.compile(r"\bVersion/[\d.]+.*\bSafari/")),
)


def ua_family(user_agent: str | None) -> str:
    """The browser's family from its User-Agent header ("other" when not recognised)."""
    text = (user_agent or "")[:1000]
    for family, pattern in _FAMILIES:
        if pattern.search(text):
            return family
    return "other"


@dataclass(frozen=True, slots=True)
class Screening:
    passed: bool
    failures: list[Failure]
    figures: Figures
    ua_family: str
    entry: Enrollment | None


def study_config(session: Session, *, slug: str) -> StudyConfig:
    study = study_store.get_study(session, slug=slug)
    version = study_store.current_version(session, study_id=study.id) if study else None
    if version is None:
        raise StudyNotFound(slug)
    return config_of(version)


def run_check(
    session: Session,
    *,
    slug: str,
    body: CheckCreate,
    user_agent: str | None,
    planner_names: Collection[str],
) -> Screening:
    """Judge the posted figures against the study's requirements, then enrol or screen out."""
    config = study_config(session, slug=slug)
    webgl_needed = needs_webgl(config)
    figures = Figures(
        window_width=body.window_width,
        window_height=body.window_height,
        rtt_ms=tuple(body.rtt_ms),
        webgl=body.webgl,
        touch_only=body.touch_only,
    )
    failures = evaluate(config.requirements, figures, webgl_needed=webgl_needed) if config.requirements.check else []
    family = ua_family(user_agent)
    record = CheckRecord(
        passed=not failures,
        reason=reason_text(failures),
        rtt_ms=figures.rtt_median_ms,
        window_width=figures.window_width,
        window_height=figures.window_height,
        webgl=figures.webgl,
        touch=figures.touch_only,
        ua_family=family,
    )
    entry: Enrollment | None = None
    if failures:
        screen_out(session, slug=slug, external_ids=body.external_ids, check=record)
    else:
        entry = enroll(session, slug=slug, external_ids=body.external_ids, planner_names=planner_names, check=record)
    return Screening(passed=not failures, failures=failures, figures=figures, ua_family=family, entry=entry)
