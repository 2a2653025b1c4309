"""The API router: it only aggregates the per-resource routers."""

from fastapi import APIRouter

from app.web.routes import (
    behaviours,
    events,
    goals,
    health,
    history,
    network,
    runner,
    runs,
    tags,
    world,
)

api_router = APIRouter()
for module in (goals, behaviours, network, world, history, runs, tags, runner, events, health):
    api_router.include_router(module.router)
