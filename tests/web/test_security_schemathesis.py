"""Generated requests (schemathesis, bounded) against the real app: never a 5xx (issue 8).

The app's own OpenAPI schema drives schemathesis' Hypothesis strategies, valid
(positive) and invalid (negative) requests, `EXAMPLES` derandomised ones per operation
and mode. They are drawn first, then sent in-process (httpx's ASGI transport) to the
app with its lifespan running on a real SQLite file and the real agent (`dbn-cake`).
A command schemathesis sends without a body gets ``Content-Type: application/json``, as
the GUI sends it (else it would only ever meet the 415 of `app.web.security`). The
endless event stream is left out. Bounded: the whole run takes seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode

from app.settings import Settings
from app.web.app import create_app

pytestmark = pytest.mark.anyio

EXAMPLES = 25
"""Generated requests per operation and mode."""
SKIPPED = {("GET", "/api/events")}
"""Endless streams."""


def _requests(operation: Any, mode: GenerationMode) -> list[dict[str, Any]]:
    """`EXAMPLES` generated requests for one operation, as httpx request arguments."""
    drawn: list[dict[str, Any]] = []

    @settings(
        max_examples=EXAMPLES,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(case=operation.as_strategy(mode))
    def draw(case: Any) -> None:
        kwargs = case.as_transport_kwargs(base_url="http://127.0.0.1")
        kwargs.pop("cookies", None)
        if "data" in kwargs and isinstance(kwargs["data"], bytes | str):
            kwargs["content"] = kwargs.pop("data")
        headers = kwargs.setdefault("headers", {})
        if kwargs["method"].upper() != "GET" and not any(
            k.lower() == "content-type" for k in headers
        ):
            headers["Content-Type"] = "application/json"  # as the GUI sends a bodiless command
        drawn.append(kwargs)

    try:
        draw()
    except Unsatisfiable:  # nothing to get wrong (no parameters, no body): no negatives
        assert mode is GenerationMode.NEGATIVE
    return drawn


async def test_schemathesis_when_generated_requests_then_no_server_error(
    database_url: str,
) -> None:
    app = create_app(Settings(database_url=database_url, scenario="dbn-cake", start_running=False))
    schema = schemathesis.openapi.from_dict(app.openapi())
    operations = [result.ok() for result in schema.get_all_operations()]
    operations = [op for op in operations if (op.method.upper(), op.path) not in SKIPPED]
    assert len(operations) >= 15
    requests = [
        request
        for operation in operations
        for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE)
        for request in _requests(operation, mode)
    ]
    statuses: list[int] = []
    failures: list[str] = []
    send: Callable[..., Any]
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, timeout=10) as client:
            send = client.request
            for request in requests:
                response = await send(**request)
                statuses.append(response.status_code)
                if response.status_code >= 500:
                    failures.append(
                        f"{request['method']} {request['url']} -> {response.text[:200]}"
                    )
    assert not failures, failures[:5]
    assert len(statuses) >= len(operations) * 2
    assert 200 in statuses and 422 in statuses  # valid requests served, bad ones refused
