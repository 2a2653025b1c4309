"""The behaviour network of the current tick: nodes (with energies) and links, as the
GUI's JSON or exported for other tools (`app.export`: GraphML, node-link JSON, DOT).

The store keeps, per tick, the selected behaviour, the energies and the position, and the
agent's snapshot of the latest tick only, so the network's structure exists for the
latest tick alone: ``tick`` names that tick (any other is answered 404 with the reason;
the energies of past ticks are in ``GET /api/history``).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, HTTPException, Query, Response, status

from app.export import FORMATS, export
from app.store import repository
from app.web.deps import RunnerDep, SessionDep

router = APIRouter(prefix="/api/network", tags=["network"])

_EXPORT_RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "the network: the GUI's JSON, or an export when `format` is given",
        "content": {f"{info.media_type}": {} for info in FORMATS.values()},
    },
    404: {"description": "`tick` is not the latest tick (past structure is not stored)"},
}


@router.get("", response_model=None, responses=_EXPORT_RESPONSES)
async def get_network(
    runner: RunnerDep,
    session: SessionDep,
    format: Annotated[
        Literal["graphml", "json", "dot"] | None,
        Query(description="export format; omitted: the GUI's nodes and links"),
    ] = None,
    tick: Annotated[
        int | None,
        Query(ge=0, le=2**62, description="the tick whose network to give (the latest only)"),
    ] = None,
) -> dict[str, Any] | Response:
    """Nodes (goals, behaviours, propositions, with energies) and links (type, source,
    target, proposition, goals) as built at the last tick (§3.4); with `format`, the same
    network as a download: GraphML, node-link JSON (networkx) or DOT."""
    network, now = await _latest(runner)
    if tick is not None and tick != now:
        stored = repository.ticks_after(session, run_id=runner.run_id, after=tick - 1, limit=1)
        if stored and stored[0].tick == tick:
            reason = (
                f"tick {tick} is in the history, but the store keeps the network of the "
                f"latest tick only (tick {now}); GET /api/history has its energies"
            )
        else:
            reason = f"run {runner.run_id} has no tick {tick} (the latest is tick {now})"
        raise HTTPException(status.HTTP_404_NOT_FOUND, reason)
    if format is None:
        return network
    info = FORMATS[format]
    filename = f"dbn-run-{runner.run_id}-tick-{now}-network.{info.extension}"
    return Response(
        export(network, format),
        media_type=f"{info.media_type}; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


async def _latest(runner: RunnerDep) -> tuple[dict[str, Any], int]:
    """The network and the tick it belongs to (read again if a tick ran in between)."""
    for _ in range(3):
        before = runner.tick
        network: dict[str, Any] = await runner.view("network")
        if runner.tick == before:
            break
    return network, before
