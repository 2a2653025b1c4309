"""The API router: it only aggregates the per-resource routers."""

from fastapi import APIRouter

from app.web.routes import (
    behaviours,
    control,
    events,
    goals,
    health,
    history,
    network,
    runner,
    runs,
    tags,
    ticks,
    whatif,
    world,
)

api_router = APIRouter()
for module in (
    goals,
    behaviours,
    control,
    network,
    world,
    history,
    runs,
    tags,
    ticks,
    whatif,
    runner,
    events,
    health,
):
    api_router.include_router(module.router)
