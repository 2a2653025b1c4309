"""The HTML pages of the GUI: goals, behaviour net, map, charts and runs (issue 4, §3.5, §5.1.3).

Each route renders one Jinja2 template from the `templates/` folder (`app.resources`); the pages
are static shells whose modules in `static/js/` fetch the JSON API and follow the SSE
stream. The app factory mounts `STATIC_DIR` at ``/static`` (the templates link there).

Everything the robot read from tags reaches the page as data and is shown with
``textContent`` by the page modules, never parsed as HTML; as defence in depth the pages
carry a Content-Security-Policy that allows scripts from this origin only.
"""

from __future__ import annotations

from typing import Final

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates

from app.resources import resource_dir
from app.web.security import CONTENT_SECURITY_POLICY

TEMPLATES_DIR: Final = resource_dir("templates")
STATIC_DIR: Final = resource_dir("static")


NAVIGATION: Final = (
    ("/", "goals", "Goals"),
    ("/network", "network", "Behaviour net"),
    ("/map", "map", "Map"),
    ("/charts", "charts", "Charts"),
    ("/compare", "compare", "Compare"),
    ("/runs", "runs", "Runs"),
)

templates = Jinja2Templates(directory=TEMPLATES_DIR)
router = APIRouter(include_in_schema=False)


def _render(request: Request, page: str, title: str) -> HTMLResponse:
    response = templates.TemplateResponse(
        request,
        f"{page}.html",
        {"page": page, "title": title, "nav": NAVIGATION, "page_script": f"{page}.js"},
        headers={
            "Content-Security-Policy": CONTENT_SECURITY_POLICY,
            "X-Content-Type-Options": "nosniff",
            "Cache-Control": "no-cache",
        },
    )
    return response


@router.get("/", response_class=HTMLResponse, name="page_goals")
def goals_page(request: Request) -> HTMLResponse:
    """Current, completed and new goals with their motivations (figures 3-6, 5-9)."""
    return _render(request, "goals", "Goals")


@router.get("/network", response_class=HTMLResponse, name="page_network")
def network_page(request: Request) -> HTMLResponse:
    """The behaviour network of the current tick, drawn from its links."""
    return _render(request, "network", "Behaviour net")


@router.get("/map", response_class=HTMLResponse, name="page_map")
def map_page(request: Request) -> HTMLResponse:
    """The robot's memory map, its position and planned path (figure 5-5)."""
    return _render(request, "map", "Map")


@router.get("/charts", response_class=HTMLResponse, name="page_charts")
def charts_page(request: Request) -> HTMLResponse:
    """Energies and selected behaviour over time (figures 4-20, 5-3, 5-11)."""
    return _render(request, "charts", "Charts")


@router.get("/compare", response_class=HTMLResponse, name="page_compare")
def compare_page(request: Request) -> HTMLResponse:
    """Two runs' energy charts side by side (a fork and its origin)."""
    return _render(request, "compare", "Compare")


@router.get("/runs", response_class=HTMLResponse, name="page_runs")
def runs_page(request: Request) -> HTMLResponse:
    """The store's robots and runs; any run opened read-only (``/runs?run=ID``)."""
    return _render(request, "runs", "Runs")
