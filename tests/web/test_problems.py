"""Every error answer is an RFC 9457 problem: ``application/problem+json`` with type,
title, status, detail (a sentence) and instance; 422 lists the failing fields, 412 carries
the current goal; the problem types are served at their ``type`` address."""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from http import HTTPStatus
from typing import Any

import httpx
import pytest

from app.settings import Settings

pytestmark = pytest.mark.anyio

MEMBERS = {"type", "title", "status", "detail", "instance"}


def assert_problem(response: httpx.Response, status: int, title: str) -> dict[str, Any]:
    assert response.status_code == status
    assert response.headers["content-type"] == "application/problem+json"
    body: dict[str, Any] = response.json()
    assert set(body) >= MEMBERS, body
    assert (body["status"], body["title"]) == (status, title)
    assert isinstance(body["detail"], str) and body["detail"]
    return body


async def test_problem_when_body_invalid_then_422_lists_each_field_with_its_message(
    service: Any,
) -> None:
    response = await service.client.post(
        service.url("reset"), json={"scenario": "", "seed": "x", "extra": 1}
    )
    body = assert_problem(response, 422, "Invalid input")
    assert body["type"] == "/problems/invalid-input" and body["instance"] == "/api/runner/reset"
    by_field = {error["field"]: error for error in body["errors"]}
    assert set(by_field) == {"scenario", "seed", "extra"}
    assert by_field["seed"]["location"] == "body" and by_field["seed"]["input"] == "x"
    assert "at least 1 character" in by_field["scenario"]["message"]
    assert body["detail"].startswith(f"{body['errors'][0]['field']}: ")


async def test_problem_when_query_invalid_then_field_is_the_parameter(service: Any) -> None:
    response = await service.client.get(service.url("get_history"), params={"limit": 0})
    body = assert_problem(response, 422, "Invalid input")
    assert [(e["location"], e["field"]) for e in body["errors"]] == [("query", "limit")]
    assert body["detail"] == "limit: Input should be greater than or equal to 1"


async def test_problem_when_nested_field_invalid_then_dotted_field(service: Any) -> None:
    goals = (await service.client.get(service.url("list_goals"))).json()
    response = await service.client.patch(
        service.url("update_goal", goal_id=goals[0]["id"]), json={"motivation": [1]}
    )
    body = assert_problem(response, 422, "Invalid input")
    assert body["errors"][0]["field"] == "motivation"


async def test_problem_when_goal_or_path_unknown_then_404(service: Any) -> None:
    body = assert_problem(
        await service.client.get(service.url("get_goal", goal_id=999)), 404, "Not Found"
    )
    assert (body["type"], body["detail"]) == ("about:blank", "no goal with id 999")
    body = assert_problem(await service.client.get("/api/nothing-here"), 404, "Not Found")
    assert body["detail"] == "nothing at /api/nothing-here"


async def test_problem_when_method_not_allowed_then_405_and_allow_header(service: Any) -> None:
    response = await service.client.put(service.url("list_goals"), json={})
    body = assert_problem(response, 405, "Method Not Allowed")
    assert "PUT" in body["detail"] and "GET" in response.headers["allow"]


async def test_problem_when_life_cycle_conflict_then_409(service: Any) -> None:
    goals = (await service.client.get(service.url("list_goals"))).json()
    response = await service.client.post(
        service.url("approve_goal", goal_id=goals[0]["id"]), json={}
    )
    body = assert_problem(response, 409, "Conflict")
    assert "not new" in body["detail"]


async def test_problem_when_if_match_stale_then_412_with_current_goal(service: Any) -> None:
    goal = (await service.client.get(service.url("list_goals"))).json()[0]
    response = await service.client.patch(
        service.url("update_goal", goal_id=goal["id"]),
        json={"motivation": 0.5},
        headers={"If-Match": '"99"'},
    )
    body = assert_problem(response, 412, "The goal changed meanwhile")
    assert body["type"] == "/problems/stale-goal"
    assert body["goal"] == goal and response.headers["etag"] == f'"{goal["version"]}"'


async def test_problem_when_refused_by_the_guard_then_403_413_415(service: Any) -> None:
    url = service.url("resume")
    cross = await service.client.post(url, json={}, headers={"Origin": "http://evil.example"})
    assert "another site" in assert_problem(cross, 403, "Forbidden")["detail"]
    text = await service.client.post(url, content=b"{}", headers={"Content-Type": "text/plain"})
    assert "application/json" in assert_problem(text, 415, "Unsupported Media Type")["detail"]
    big = await service.client.post(
        url, content=b"{" + b" " * 70_000 + b"}", headers={"Content-Type": "application/json"}
    )
    body = assert_problem(big, 413, HTTPStatus(413).phrase)  # "Content Too Large" from 3.13
    assert "65536" in body["detail"] and body["instance"] == "/api/runner/resume"


async def test_problem_when_host_not_trusted_then_400(service: Any) -> None:
    response = await service.client.get("/api/goals", headers={"Host": "evil.example"})
    assert "'evil.example'" in assert_problem(response, 400, "Bad Request")["detail"]


@pytest.fixture
async def token_service(
    start_service: Callable[..., Any], make_settings: Callable[..., Settings]
) -> AsyncIterator[Any]:
    async with start_service(make_settings(host="0.0.0.0", token="t" * 24)) as running:
        yield running


async def test_problem_when_token_missing_or_wrong_then_401(token_service: Any) -> None:
    api = await token_service.client.get("/api/goals")
    assert "token is required" in assert_problem(api, 401, "Unauthorized")["detail"]
    login = await token_service.client.get("/login", params={"token": "wrong"})
    assert "wrong or missing token" in assert_problem(login, 401, "Unauthorized")["detail"]


async def test_problem_when_route_fails_unexpectedly_then_500_without_traceback(
    start_service: Callable[..., Any], make_settings: Callable[..., Settings]
) -> None:
    from fastapi import FastAPI

    async with start_service(make_settings()) as service:
        app: FastAPI = service.app

        @app.get("/api/explode")
        def explode() -> None:
            raise RuntimeError("secret internals")

        transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)
        async with httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1") as client:
            response = await client.get("/api/explode")
    body = assert_problem(response, 500, "Internal Server Error")
    assert "secret internals" not in response.text and "service log" in body["detail"]


async def test_problem_types_when_fetched_then_title_and_meaning(service: Any) -> None:
    for kind, title in (("invalid-input", "Invalid input"), ("stale-goal", "The goal changed")):
        response = await service.client.get(f"/problems/{kind}")
        assert response.status_code == 200 and response.text.startswith(title)
    assert_problem(await service.client.get("/problems/nope"), 404, "Not Found")
