"""Error responses: validation errors as FastAPI's usual 422, short and safe for any input.

FastAPI echoes the rejected input in each error. Here the echo is an *excerpt*: text and
keys longer than `EXCERPT_CHARS` are cut (``…`` marks the cut), a rejected object or
list is shown as the start of its compact JSON, and non-finite numbers as strings (a
``NaN`` would make the answer invalid JSON). At most `MAX_ERRORS` errors are listed, so
however large the body (the size limit lets 64 KiB through), the answer stays small.
"""

from __future__ import annotations

import json
import math
from typing import Any, Final

from fastapi import Request, status
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

EXCERPT_CHARS: Final = 80
"""Longest text echoed from the input in a 422."""
MAX_ERRORS: Final = 10
"""Most errors listed in one 422."""


MAX_MESSAGE_CHARS: Final = 300
"""Longest error message (a message may quote the input)."""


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


def _error(item: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "loc": [p if isinstance(p, int) else _cut(str(p)) for p in item.get("loc", ())],
        "msg": _cut(str(item.get("msg", "")), MAX_MESSAGE_CHARS),
        "type": str(item.get("type", "")),
    }
    if "input" in item:
        out["input"] = excerpt(item["input"])
    return out


async def validation_error_handler(request: Request, exc: Exception) -> JSONResponse:
    """422 with ``{"detail": [{"loc", "msg", "type", "input"}, ...]}`` (input an excerpt)."""
    assert isinstance(exc, RequestValidationError)
    errors = list(exc.errors())
    detail = [_error(dict(item)) for item in errors[:MAX_ERRORS]]
    if len(errors) > MAX_ERRORS:
        detail.append(
            {"loc": [], "msg": f"and {len(errors) - MAX_ERRORS} more errors", "type": "more"}
        )
    return JSONResponse(
        status_code=status.HTTP_422_UNPROCESSABLE_CONTENT, content={"detail": detail}
    )
