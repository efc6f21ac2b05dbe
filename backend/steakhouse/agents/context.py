"""Everything static an agent needs about one kitchen, built once and shared (immutable)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from steakhouse.domain.layout import Layout
from steakhouse.domain.paths import PathTables, build_path_tables
from steakhouse.perception.fov import FovConfig, fov_table
from steakhouse.perception.knowledge import KnowledgeModel


@dataclass(frozen=True)
class Kitchen:
    layout: Layout
    paths: PathTables
    knowledge: KnowledgeModel
    fov: FovConfig
    kb_delay: int

    def __reduce__(self) -> tuple[Any, tuple[Layout, FovConfig, int]]:
        # Pickled (and deep-copied) as the call that builds it: another process builds its own
        # tables instead of receiving them, and within one process the cached kitchen is shared.
        return (kitchen, (self.layout, self.fov, self.kb_delay))


DEFAULT_FOV = FovConfig()


@lru_cache(maxsize=64)
def kitchen(layout: Layout, fov: FovConfig = DEFAULT_FOV, kb_delay: int = 3) -> Kitchen:
    knowledge = KnowledgeModel(layout, fov_table(layout, fov), kb_delay)
    return Kitchen(layout, build_path_tables(layout), knowledge, fov, kb_delay)
