"""``GET /docs``: Swagger UI from the vendored files in ``static/vendor/swagger-ui/``;
``GET /problems/<name>``: what each of the service's problem types means (the ``type`` of
an RFC 9457 error answer, `app.web.errors`).

FastAPI's own docs page loads Swagger UI from a CDN (blank offline); this one serves the
same page (`fastapi.openapi.docs.get_swagger_ui_html`) with local URLs. The page starts
Swagger UI with one inline script, which the site-wide policy forbids; the page's own
Content-Security-Policy allows exactly that script by a fresh nonce per response.
"Try it out" on a bodiless command sends ``{}`` as JSON (`REQUEST_INTERCEPTOR`), as the
service requires of every change.
"""

from __future__ import annotations

import secrets

from fastapi import APIRouter, HTTPException, Request
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse, PlainTextResponse

from app.web.errors import PROBLEM_TYPES
from app.web.security import CONTENT_SECURITY_POLICY

router = APIRouter(include_in_schema=False)

VENDOR = "/static/vendor/swagger-ui"
REQUEST_INTERCEPTOR = (
    "requestInterceptor: (req) => {"
    " const verb = String(req.method || 'GET').toUpperCase();"
    " if (['POST', 'PATCH', 'PUT', 'DELETE'].includes(verb) && !req.body) {"
    " req.headers['Content-Type'] = 'application/json'; req.body = '{}'; }"
    " return req; },\n    presets: ["
)


@router.get("/docs", name="docs", response_class=HTMLResponse)
def docs(request: Request) -> HTMLResponse:
    """The interactive API documentation (Swagger UI 5, vendored)."""
    page = get_swagger_ui_html(
        openapi_url=str(request.app.openapi_url),
        title=f"{request.app.title} · API",
        swagger_js_url=f"{VENDOR}/swagger-ui-bundle.js",
        swagger_css_url=f"{VENDOR}/swagger-ui.css",
        swagger_favicon_url=f"{VENDOR}/favicon-32x32.png",
        oauth2_redirect_url=None,
    )
    nonce = secrets.token_urlsafe(16)
    html = bytes(page.body).decode().replace("<script>", f'<script nonce="{nonce}">')
    html = html.replace("presets: [", REQUEST_INTERCEPTOR, 1)
    policy = CONTENT_SECURITY_POLICY.replace(
        "script-src 'self'", f"script-src 'self' 'nonce-{nonce}'"
    )
    return HTMLResponse(
        html, headers={"Content-Security-Policy": policy, "Cache-Control": "no-store"}
    )


@router.get("/problems/{name}", name="problem_type", response_class=PlainTextResponse)
def problem_type(name: str) -> PlainTextResponse:
    """The title and meaning of one problem type."""
    if name not in PROBLEM_TYPES:
        raise HTTPException(404, f"no problem type {name[:80]!r}")
    title, description = PROBLEM_TYPES[name]
    return PlainTextResponse(f"{title}\n\n{description}\n")
