"""Wireless tags the robot has read in the current run, accepted or rejected (table 3-1).

Each tag carries ``warnings`` about look-alike names (`app.agent.tags.name_warnings`):
its goal and behaviour names are compared with every goal and behaviour the run knows.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.agent.tags import KnownName, metadata_view, name_warnings, tag_names
from app.store import repository
from app.web.deps import RunIdDep, SessionDep
from app.web.schemas import TagOut

router = APIRouter(prefix="/api/tags", tags=["tags"])


@router.get("", response_model=list[TagOut])
def list_tags(run_id: RunIdDep, session: SessionDep) -> list[dict[str, Any]]:
    """Every tag read (in the current run or ``?run=``), oldest first; a rejected tag
    carries its human-readable reason, and any tag its look-alike ``warnings`` and its
    validated ``metadata``."""
    known = [
        KnownName(row.name, "goal", row.source_tag)
        for row in repository.list_goals(session, run_id=run_id)
    ] + [
        KnownName(row.name, "behaviour", row.source_tag)
        for row in repository.list_behaviours(session, run_id=run_id)
    ]
    return [
        {
            "id": row.id,
            "tick": row.tick,
            "object": row.object,
            "accepted": row.accepted,
            "reason": row.reason,
            "raw": row.raw,
            "warnings": name_warnings(tag_names(row.raw), known),
            "metadata": metadata_view(row.raw),
        }
        for row in repository.list_tags(session, run_id=run_id)
    ]
