"""Glue between a study's config and the storage-layer exports.

The storage layer (store/export.py) knows rows and columns but not study configs; this module
reads the config (questionnaire items of every version, the session timeout) into the
`ExportContext` it needs. Both `steakhouse export` and the admin routes use it. (No pandas or
statsmodels here: `steakhouse export` stays light; the analysis is in services/analysis.py.)
"""

from __future__ import annotations

from sqlalchemy.orm import Session

from steakhouse.server.services.catalog import config_of
from steakhouse.server.services.enrollment import active_cutoff
from steakhouse.store.export import external_keys_of
from steakhouse.store.export_columns import ExportContext, ItemInfo
from steakhouse.store.models import Study
from steakhouse.store.types import utcnow


def export_context(session: Session, study: Study) -> ExportContext:
    """The study's export context; questionnaire items from every config version, newest first."""
    versions = sorted(study.versions, key=lambda v: v.version, reverse=True)
    if not versions:
        raise LookupError(f"study {study.slug!r} has no config version")
    items: dict[str, ItemInfo] = {}
    for version in versions:
        for item in config_of(version).questionnaire.all_items:
            items.setdefault(
                item.id,
                ItemInfo(
                    id=item.id,
                    prompt=item.prompt,
                    kind=item.kind,
                    min=item.min if item.kind == "scale" else None,
                    max=item.max if item.kind == "scale" else None,
                    step=item.step if item.kind == "scale" else None,
                    anchors=item.anchors,
                ),
            )
    return ExportContext(
        study_slug=study.slug,
        study_id=study.id,
        active_since=active_cutoff(config_of(versions[0]), utcnow()),
        items=tuple(items.values()),
        external_keys=external_keys_of(session, study_id=study.id),
    )
