"""Public study information, shown on the entry page before a participant enters."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, status

from steakhouse.server.deps import SessionDep
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.schemas.study import RequirementsPublic, StudyPublic
from steakhouse.server.services.catalog import config_of
from steakhouse.store import studies as study_store
from steakhouse.study.screening import needs_webgl

router = APIRouter(prefix="/api/studies", tags=["studies"])


@router.get("/{slug}", response_model=StudyPublic, responses=error_responses(404, 422))
def read_study(slug: str, session: SessionDep) -> StudyPublic:
    study = study_store.get_study(session, slug=slug)
    version = study_store.current_version(session, study_id=study.id) if study else None
    if version is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {slug!r}")
    config = config_of(version)
    practice = 1 if config.practice else 0
    return StudyPublic(
        slug=config.slug,
        title=config.title,
        consent=config.consent,
        instructions=config.instructions,
        trials_total=practice + len(config.conditions) * config.trials_per_condition,
        requirements=RequirementsPublic(**config.requirements.model_dump(exclude={"webgl"}), webgl=needs_webgl(config)),
    )
