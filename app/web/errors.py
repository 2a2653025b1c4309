"""Error responses as RFC 9457 problem details (``application/problem+json``).

Every error the service answers has the members ``type`` (a URI reference: ``about:blank``
for a plain HTTP error, else one of `PROBLEM_TYPES`, each served at ``/problems/<name>``),
``title`` (the kind of problem, the same for every occurrence), ``status`` (the HTTP
status), ``detail`` (a human-readable sentence about this occurrence) and ``instance``
(the request path). Validation errors (422) add ``errors``: one ``{"field", "message",
"location", "type", "input"}`` per failing field, ``field`` the dotted path inside the
body, query or path (``location``), e.g. ``{"field": "motivation", "message": "Input
should be less than or equal to 1", "location": "body", …}``; their ``detail`` joins
the first messages as ``field: message``. A stale ``If-Match`` (412) adds ``goal``, the
goal as it is now.

The 422 echoes the rejected input as an *excerpt*: text and keys longer than
`EXCERPT_CHARS` are cut (``…`` marks the cut), a rejected object or list is shown as the
start of its compact JSON, and non-finite numbers as strings (a ``NaN`` would make the
answer invalid JSON). At most `MAX_ERRORS` errors are listed, so however large the body
(the size limit lets 64 KiB through), the answer stays small.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from http import HTTPStatus
from typing import Any, Final

from fastapi import Request, status
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

logger = logging.getLogger(__name__)

PROBLEM_MEDIA_TYPE: Final = "application/problem+json"
EXCERPT_CHARS: Final = 80
"""Longest text echoed from the input in a 422."""
MAX_ERRORS: Final = 10
"""Most errors listed in one 422."""
MAX_MESSAGE_CHARS: Final = 300
"""Longest error message (a message may quote the input)."""

PROBLEM_TYPES: Final[Mapping[str, tuple[str, str]]] = {
    "invalid-input": (
        "Invalid input",
        "The request's body, query or path did not validate; `errors` lists each failing "
        "field with its message, location, error type and an excerpt of the input.",
    ),
    "stale-goal": (
        "The goal changed meanwhile",
        "The If-Match header named an older version of the goal: someone changed it first. "
        "`goal` is the goal as it is now; nothing was changed. Send again with its version.",
    ),
}
"""The service's own problem types: name -> (title, description)."""


def problem_type(name: str) -> str:
    """The ``type`` URI reference of one of `PROBLEM_TYPES`."""
    if name not in PROBLEM_TYPES:
        raise KeyError(name)
    return f"/problems/{name}"


def problem_body(
    status_code: int,
    detail: str,
    *,
    kind: str | None = None,
    instance: str | None = None,
    **extensions: Any,
) -> dict[str, Any]:
    """The members of a problem (`kind` one of `PROBLEM_TYPES`, else ``about:blank``
    with the status phrase as title)."""
    if kind is None:
        try:
            title = HTTPStatus(status_code).phrase
        except ValueError:
            title = "Error"
        body: dict[str, Any] = {"type": "about:blank", "title": title}
    else:
        body = {"type": problem_type(kind), "title": PROBLEM_TYPES[kind][0]}
    body.update(status=status_code, detail=detail)
    if instance is not None:
        body["instance"] = instance
    body.update(extensions)
    return body


def problem(
    status_code: int,
    detail: str,
    *,
    kind: str | None = None,
    request: Request | None = None,
    headers: Mapping[str, str] | None = None,
    **extensions: Any,
) -> JSONResponse:
    """An ``application/problem+json`` response (see the module docstring)."""
    instance = None if request is None else request.url.path
    return JSONResponse(
        problem_body(status_code, detail, kind=kind, instance=instance, **extensions),
        status_code=status_code,
        headers=dict(headers or {}),
        media_type=PROBLEM_MEDIA_TYPE,
    )


class ProblemError(Exception):
    """Raised by a route to answer with a problem of its own kind and extension members
    (rendered by `problem_error_handler`, which knows the request)."""

    def __init__(
        self,
        status_code: int,
        detail: str,
        *,
        kind: str | None = None,
        headers: Mapping[str, str] | None = None,
        **extensions: Any,
    ) -> None:
        super().__init__(detail)
        self.status_code = status_code
        self.detail = detail
        self.kind = kind
        self.headers = dict(headers or {})
        self.extensions = extensions


async def problem_error_handler(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ProblemError)
    return problem(
        exc.status_code,
        exc.detail,
        kind=exc.kind,
        request=request,
        headers=exc.headers,
        **exc.extensions,
    )


def _cut(text: str, limit: int = EXCERPT_CHARS) -> str:
    return text if len(text) <= limit else text[:limit] + "…"


def excerpt(value: Any) -> Any:
    """A short, JSON-safe stand-in for a rejected input value."""
    if value is None or isinstance(value, bool | int):
        return value if not isinstance(value, int) or abs(value) < 10**18 else _cut(str(value))
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return _cut(value)
    if isinstance(value, bytes):
        return _cut(value.decode("utf-8", errors="replace"))
    try:
        text = json.dumps(value, separators=(",", ":"), ensure_ascii=False, default=str)
    except (TypeError, ValueError, RecursionError):
        text = type(value).__name__
    return _cut(text)


def field_error(item: Mapping[str, Any]) -> dict[str, Any]:
    """One pydantic error as ``{"field", "message", "location", "type", "input"?}``."""
    loc = [p if isinstance(p, int) else _cut(str(p)) for p in item.get("loc", ())]
    location = str(loc[0]) if loc and loc[0] in ("body", "query", "path", "header") else None
    path = loc[1:] if location is not None else loc
    out: dict[str, Any] = {
        "field": ".".join(str(p) for p in path),
        "message": _cut(str(item.get("msg", "")), MAX_MESSAGE_CHARS),
        "location": location,
        "type": str(item.get("type", "")),
    }
    if "input" in item:
        out["input"] = excerpt(item["input"])
    return out


def validation_detail(errors: list[dict[str, Any]], total: int) -> str:
    """``field: message; …`` of the first three errors, and how many more there are."""
    parts = [f"{e['field']}: {e['message']}" if e["field"] else e["message"] for e in errors[:3]]
    if total > len(parts):
        parts.append(f"and {total - len(parts)} more")
    return "; ".join(parts) or "the request did not validate"


async def validation_error_handler(request: Request, exc: Exception) -> JSONResponse:
    """422 problem with ``errors`` (each input an excerpt)."""
    assert isinstance(exc, RequestValidationError)
    raw = list(exc.errors())
    errors = [field_error(dict(item)) for item in raw[:MAX_ERRORS]]
    more: dict[str, Any] = {"more_errors": len(raw) - MAX_ERRORS} if len(raw) > MAX_ERRORS else {}
    return problem(
        status.HTTP_422_UNPROCESSABLE_CONTENT,
        validation_detail(errors, len(raw)),
        kind="invalid-input",
        request=request,
        errors=errors,
        **more,
    )


async def http_error_handler(request: Request, exc: Exception) -> JSONResponse:
    """Every `HTTPException` (the routes' 404/409/503, unknown paths, 405) as a problem."""
    assert isinstance(exc, StarletteHTTPException)
    detail = exc.detail if isinstance(exc.detail, str) else HTTPStatus(exc.status_code).phrase
    if exc.status_code == status.HTTP_404_NOT_FOUND and detail == "Not Found":
        detail = f"nothing at {_cut(request.url.path)}"
    elif exc.status_code == status.HTTP_405_METHOD_NOT_ALLOWED:
        detail = f"{request.method} is not allowed on {_cut(request.url.path)}"
    return problem(exc.status_code, detail, request=request, headers=exc.headers)


async def internal_error_handler(request: Request, exc: Exception) -> JSONResponse:
    """An unexpected exception: 500 problem (the traceback goes to the log, not the client)."""
    logger.error("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
    return problem(
        status.HTTP_500_INTERNAL_SERVER_ERROR,
        "the service failed to answer this request; the service log has the details",
        request=request,
    )
