"""Study configs in the database: loading `studies/` at startup and the admin's replacements.

Each distinct config is a version; new participants get the newest, existing ones keep theirs.
A file from `studies/` adds a version only when the file changed since it was last loaded, so
a config put through the admin API stays current across restarts until the file is edited.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.orm import Session

from steakhouse.store import studies as study_store
from steakhouse.store.models import Study, StudyVersion
from steakhouse.study.check import CheckedStudy
from steakhouse.study.config import StudyConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class StoredVersion:
    study: Study
    version: StudyVersion
    created_study: bool
    changed: bool


def config_of(version: StudyVersion) -> StudyConfig:
    return StudyConfig.model_validate(version.config)


def store_config(
    session: Session,
    *,
    checked: CheckedStudy,
    origin: str,
    source_text: str | None,
    keep_if_origin_unchanged: bool = False,
) -> StoredVersion:
    """Add a version unless the config equals the current one. Flushes; caller commits."""
    config = checked.config
    digest = config.config_hash()
    study = study_store.get_study(session, slug=config.slug)
    created = study is None
    if study is None:
        study = study_store.create_study(session, slug=config.slug)
    current = study_store.current_version(session, study_id=study.id)
    if current is not None and current.config_hash == digest:
        return StoredVersion(study, current, created, changed=False)
    if current is not None and keep_if_origin_unchanged:
        last = study_store.latest_version_from(session, study_id=study.id, origin=origin)
        if last is not None and last.config_hash == digest:
            return StoredVersion(study, current, created, changed=False)
    version = study_store.add_version(
        session,
        study=study,
        config=config.model_dump(mode="json"),
        config_hash=digest,
        origin=origin,
        source_text=source_text,
        warnings=checked.warnings,
    )
    log.info("study %s: version %d from %s", config.slug, version.version, origin)
    return StoredVersion(study, version, created, changed=True)


def sync_study_files(session: Session, *, studies: Iterable[CheckedStudy]) -> list[StoredVersion]:
    stored = []
    for checked in studies:
        path = Path(checked.source)
        text = path.read_text(encoding="utf-8")
        stored.append(
            store_config(
                session,
                checked=checked,
                origin=f"file:{path.name}",
                source_text=text,
                keep_if_origin_unchanged=True,
            )
        )
        for warning in checked.warnings:
            log.warning("%s", warning)
    session.commit()
    return stored
