"""Behaviours the robot knows, with their lists, action, source tag and network membership."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.web.convert import behaviour_view
from app.web.deps import RunnerDep
from app.web.schemas import BehaviourOut

router = APIRouter(prefix="/api/behaviours", tags=["behaviours"])


@router.get("", response_model=list[BehaviourOut])
async def list_behaviours(runner: RunnerDep) -> list[dict[str, Any]]:
    """Every known behaviour, as of the last tick."""
    return [behaviour_view(view) for view in await runner.view("behaviours")]
