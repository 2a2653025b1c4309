"""``GET /login?token=...``: the GUI's login (issue 8, `app.web.security`).

A right token sets the HttpOnly, ``SameSite=Strict`` cookie that the pages and the event
stream then carry, and redirects to ``/`` (so the token leaves the address bar); a wrong
one gets 401. An open (loopback) service just redirects.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import RedirectResponse, Response

from app.web.errors import problem
from app.web.security import TOKEN_COOKIE, AccessGate

router = APIRouter(include_in_schema=False)

COOKIE_MAX_AGE = 30 * 24 * 3600
"""Seconds the login cookie lasts (30 days)."""


@router.get("/login", name="login")
def login(request: Request, token: Annotated[str | None, Query(max_length=512)] = None) -> Response:
    """Check the token, set the login cookie and go to the goals page."""
    gate: AccessGate = request.app.state.access
    if gate.open:
        return RedirectResponse("/", status_code=303)
    if not gate.admits(token):
        return problem(
            401,
            "wrong or missing token; open the login URL printed when the service started",
            request=request,
        )
    assert token is not None
    response = RedirectResponse("/", status_code=303)
    response.set_cookie(
        TOKEN_COOKIE,
        token,
        max_age=COOKIE_MAX_AGE,
        path="/",
        httponly=True,
        samesite="strict",
        secure=request.url.scheme == "https",
    )
    return response
