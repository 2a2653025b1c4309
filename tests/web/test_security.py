"""Access, CSRF, rebinding, limits and headers (issue 8), over HTTP against the real app.

Each rule is checked through the app as a client meets it: the scripted agent, a real
SQLite file, the lifespan running. Token mode is what a non-loopback bind gets; the
settings say ``host="0.0.0.0"`` without binding anything (the tests talk in-process).
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from typing import Any

import anyio
import httpx
import pytest
from sqlalchemy import select

from app.settings import Settings
from app.store.db import make_engine, make_sessionmaker
from app.store.models import AccessToken
from app.web.app import create_app
from app.web.security import CONTENT_SECURITY_POLICY, hash_token

pytestmark = pytest.mark.anyio

TOKEN = "s3cret-token-for-the-tests-0123456789"
BEARER = {"Authorization": f"Bearer {TOKEN}"}
JSON = {"Content-Type": "application/json"}


async def _running(service: Any) -> bool:
    return bool((await service.client.get(service.url("get_runner"))).json()["running"])


# --- access ------------------------------------------------------------------------


async def test_access_when_loopback_bind_then_open_without_token(service: Any) -> None:
    response = await service.client.get(service.url("list_goals"))
    assert response.status_code == 200


@pytest.fixture
async def token_service(
    start_service: Callable[..., Any], make_settings: Callable[..., Settings]
) -> AsyncIterator[Any]:
    async with start_service(make_settings(host="0.0.0.0", token=TOKEN)) as running:
        yield running


async def test_access_when_non_loopback_and_no_token_then_401_with_short_message(
    token_service: Any,
) -> None:
    response = await token_service.client.get(token_service.url("list_goals"))
    assert response.status_code == 401
    assert response.headers["www-authenticate"] == "Bearer"
    assert "token is required" in response.json()["detail"]
    assert len(response.content) < 300


@pytest.mark.parametrize(
    "headers",
    [
        {"Authorization": "Bearer wrong-token"},
        {"Authorization": f"Basic {TOKEN}"},
        {"Authorization": f"Bearer {TOKEN}x"},
        {"Cookie": "dbn_token=wrong"},
    ],
)
async def test_access_when_wrong_token_then_401(token_service: Any, headers: Any) -> None:
    response = await token_service.client.get(token_service.url("list_goals"), headers=headers)
    assert response.status_code == 401


async def test_access_when_bearer_token_then_rest_works_reads_and_writes(
    token_service: Any,
) -> None:
    client, url = token_service.client, token_service.url
    assert (await client.get(url("list_goals"), headers=BEARER)).status_code == 200
    response = await client.post(url("step"), headers=BEARER, json={})
    assert response.status_code == 200
    assert response.json()["tick"]["tick"] == 1


async def test_access_when_healthz_then_open_without_token(token_service: Any) -> None:
    assert (await token_service.client.get("/healthz")).status_code == 200


async def test_login_when_wrong_token_then_401_and_no_cookie(token_service: Any) -> None:
    response = await token_service.client.get("/login", params={"token": "nope"})
    assert response.status_code == 401
    assert "set-cookie" not in response.headers


async def test_login_when_right_token_then_httponly_strict_cookie_and_redirect_to_root(
    token_service: Any,
) -> None:
    client = token_service.client
    response = await client.get("/login", params={"token": TOKEN})
    assert response.status_code == 303
    assert response.headers["location"] == "/"
    cookie = response.headers["set-cookie"]
    assert cookie.startswith(f"dbn_token={TOKEN};")
    assert "HttpOnly" in cookie
    assert "SameSite=strict" in cookie or "SameSite=Strict" in cookie
    # the client keeps the cookie: the page, the API and writes work without a header
    assert (await client.get("/")).status_code == 200
    assert (await client.get(token_service.url("list_goals"))).status_code == 200
    assert (await client.post(token_service.url("step"), json={})).status_code == 200


async def test_access_when_event_stream_then_401_without_and_events_with_cookie(
    start_live_server: Callable[..., Any], make_settings: Callable[..., Settings], sse_reader: Any
) -> None:
    async with (
        start_live_server(make_settings(host="0.0.0.0", token=TOKEN)) as live,
        httpx.AsyncClient(timeout=5) as client,
    ):
        refused = await client.get(live.url("events"))
        assert refused.status_code == 401
        cookies = {"dbn_token": TOKEN}
        with anyio.fail_after(10):
            async with client.stream("GET", live.url("events"), cookies=cookies) as stream:
                assert stream.status_code == 200
                frame = await sse_reader(stream).next()
                assert frame.event == "snapshot"


async def test_access_when_no_token_configured_then_one_generated_stored_hashed_and_kept(
    make_settings: Callable[..., Settings], scripted_agents: Any, database_url: str
) -> None:
    told: list[str] = []
    settings = make_settings(host="0.0.0.0")
    for _ in range(2):  # a second start keeps the first token and announces nothing
        app = create_app(settings, agents=scripted_agents(), on_new_token=told.append)
        async with app.router.lifespan_context(app):
            transport = httpx.ASGITransport(app=app)
            async with httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1") as c:
                assert (await c.get("/api/goals")).status_code == 401
                headers = {"Authorization": f"Bearer {told[0]}"}
                assert (await c.get("/api/goals", headers=headers)).status_code == 200
    assert len(told) == 1 and len(told[0]) >= 40
    engine = make_engine(database_url)
    try:
        with make_sessionmaker(engine)() as session:
            stored = list(session.scalars(select(AccessToken.token_sha256)))
    finally:
        engine.dispose()
    assert stored == [hash_token(told[0])]
    assert told[0] not in stored[0]


# --- CSRF ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("headers", "body"),
    [
        ({}, None),
        ({"Content-Type": "text/plain"}, b"{}"),
        ({"Content-Type": "application/x-www-form-urlencoded"}, b"a=1"),
        ({"Content-Type": "multipart/form-data; boundary=x"}, b"--x--"),
    ],
)
async def test_csrf_when_command_not_json_then_415_and_runner_unchanged(
    service: Any, headers: Any, body: Any
) -> None:
    response = await service.client.post(service.url("resume"), headers=headers, content=body)
    assert response.status_code == 415
    assert "application/json" in response.json()["detail"]
    assert not await _running(service)


@pytest.mark.parametrize(
    "headers",
    [
        {"Origin": "http://evil.example"},
        {"Origin": "http://127.0.0.1:9"},
        {"Origin": "null"},
        {"Sec-Fetch-Site": "cross-site"},
    ],
)
async def test_csrf_when_other_origin_then_403_and_runner_unchanged(
    service: Any, headers: Any
) -> None:
    response = await service.client.post(service.url("resume"), headers=headers, json={})
    assert response.status_code == 403
    assert not await _running(service)


@pytest.mark.parametrize(
    "headers", [{}, {"Origin": "http://127.0.0.1"}, {"Sec-Fetch-Site": "same-origin"}]
)
async def test_csrf_when_same_origin_or_no_origin_json_then_accepted(
    service: Any, headers: Any
) -> None:
    response = await service.client.post(service.url("resume"), headers=headers, json={})
    assert response.status_code == 200
    assert await _running(service)


async def test_csrf_when_patch_goal_as_form_then_415_and_motivation_unchanged(
    service: Any,
) -> None:
    goals = (await service.client.get(service.url("list_goals"))).json()
    url = service.url("update_goal", goal_id=goals[0]["id"])
    response = await service.client.patch(url, data={"motivation": "0"})
    assert response.status_code == 415
    after = (await service.client.get(service.url("list_goals"))).json()
    assert after[0]["motivation"] == goals[0]["motivation"] == 1.0


# --- DNS rebinding ------------------------------------------------------------------


@pytest.mark.parametrize("host", ["evil.example", "evil.example:8000", "127.0.0.1.evil.example"])
async def test_host_when_not_trusted_then_400(service: Any, host: str) -> None:
    response = await service.client.get(service.url("list_goals"), headers={"Host": host})
    assert response.status_code == 400


@pytest.mark.parametrize("host", ["localhost:8000", "127.0.0.1", "[::1]:8000"])
async def test_host_when_default_trusted_then_served(service: Any, host: str) -> None:
    response = await service.client.get(service.url("list_goals"), headers={"Host": host})
    assert response.status_code == 200


async def test_host_when_allowed_hosts_set_then_only_those(
    start_service: Callable[..., Any], make_settings: Callable[..., Settings]
) -> None:
    settings = make_settings(allowed_hosts="robot.lan, 127.0.0.1")
    assert settings.trusted_hosts() == ["robot.lan", "127.0.0.1"]
    async with start_service(settings) as service:
        get = service.client.get
        assert (await get("/api/goals", headers={"Host": "robot.lan:8000"})).status_code == 200
        assert (await get("/api/goals", headers={"Host": "localhost"})).status_code == 400


def test_settings_when_allowed_hosts_from_environment_then_split_on_commas(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("DBN_ALLOWED_HOSTS", "robot.lan,10.0.0.7 , ::1")
    monkeypatch.setenv("DBN_TOKEN", TOKEN)
    monkeypatch.setenv("DBN_MAX_BODY_BYTES", "4096")
    settings = Settings(host="10.0.0.7")
    assert settings.trusted_hosts() == ["robot.lan", "10.0.0.7", "[::1]"]
    assert settings.token is not None and settings.token.get_secret_value() == TOKEN
    assert settings.max_body_bytes == 4096
    assert not settings.open_access
    assert Settings(host="127.5.6.7").open_access and Settings(host="::1").open_access
    assert Settings(host="localhost").open_access
    assert not Settings(host="127.0.0.1", require_token=True).open_access


# --- headers ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("method", "path", "headers", "status"),
    [
        ("GET", "/", {}, 200),
        ("GET", "/api/goals", {}, 200),
        ("GET", "/static/js/live.js", {}, 200),
        ("GET", "/api/nothing-here", {}, 404),
        ("GET", "/api/goals", {"Host": "evil.example"}, 400),
        ("POST", "/api/runner/pause", {"Content-Type": "text/plain"}, 415),
        ("GET", "/api/history?after=x", {}, 422),
    ],
)
async def test_headers_when_any_response_then_security_headers_present(
    service: Any, method: str, path: str, headers: Any, status: int
) -> None:
    response = await service.client.request(method, path, headers=headers)
    assert response.status_code == status
    assert response.headers["x-content-type-options"] == "nosniff"
    assert response.headers["referrer-policy"] == "no-referrer"
    csp = response.headers["content-security-policy"]
    assert "frame-ancestors 'none'" in csp
    assert (
        "script-src 'self'" in csp
        and "unsafe-inline" not in csp.split("script-src")[1].split(";")[0]
    )


async def test_headers_when_token_refused_then_security_headers_present(token_service: Any) -> None:
    response = await token_service.client.get("/api/goals")
    assert response.status_code == 401
    assert response.headers["content-security-policy"] == CONTENT_SECURITY_POLICY


# --- limits -------------------------------------------------------------------------


async def test_limit_when_body_above_64_kib_then_413_before_parsing(service: Any) -> None:
    body = b'{"scenario": "' + b"x" * 70_000 + b'", "seed": 1}'
    response = await service.client.post(service.url("reset"), content=body, headers=JSON)
    assert response.status_code == 413
    assert "65536" in response.json()["detail"]


async def test_limit_when_chunked_body_above_limit_then_413(service: Any) -> None:
    async def chunks() -> AsyncIterator[bytes]:
        yield b'{"scenario": "'
        for _ in range(20):
            yield b"x" * 8_192
        yield b'"}'

    response = await service.client.post(service.url("reset"), content=chunks(), headers=JSON)
    assert "content-length" not in response.request.headers
    assert response.status_code == 413


async def test_limit_when_chunked_body_small_then_parsed(service: Any) -> None:
    async def chunks() -> AsyncIterator[bytes]:
        yield b'{"tick_rate":'
        yield b" 12.5}"

    response = await service.client.patch(
        service.url("update_runner"), content=chunks(), headers=JSON
    )
    assert response.status_code == 200
    assert response.json()["tick_rate"] == 12.5


async def test_limit_when_422_on_large_input_then_echo_is_a_short_excerpt(service: Any) -> None:
    response = await service.client.post(
        service.url("reset"), json={"scenario": "y" * 60_000, "seed": 1}
    )
    assert response.status_code == 422
    assert len(response.content) < 2_000
    echoed = response.json()["errors"][0]["input"]
    assert echoed.startswith("yyy") and echoed.endswith("…") and len(echoed) <= 81


async def test_limit_when_unknown_fields_with_huge_names_then_422_is_short(service: Any) -> None:
    body = {f"{'k' * 5_000}{i}": i for i in range(12)}
    response = await service.client.patch(service.url("update_runner"), json=body)
    assert response.status_code == 422
    assert len(response.content) < 4_000


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("get_history", {"after": 2**63}),
        ("get_history", {"after": -(2**63) - 1}),
        ("get_history", {"limit": 2**63}),
        ("get_history", {"limit": 0}),
    ],
)
async def test_integers_when_outside_sqlite_range_then_422(
    service: Any, name: str, params: Any
) -> None:
    response = await service.client.get(service.url(name), params=params)
    assert response.status_code == 422


async def test_integers_when_history_at_sqlite_bounds_then_200(service: Any) -> None:
    for after in (2**63 - 1, -(2**63)):
        response = await service.client.get(service.url("get_history"), params={"after": after})
        assert response.status_code == 200
        assert response.json() == []


@pytest.mark.parametrize("seed", [2**63, -(2**63) - 1, 10**30, True, "3", 1.5])
async def test_reset_when_seed_out_of_range_or_not_integer_then_422(
    service: Any, seed: Any
) -> None:
    before = (await service.client.get(service.url("get_runner"))).json()
    response = await service.client.post(
        service.url("reset"), json={"scenario": before["scenario"], "seed": seed}
    )
    assert response.status_code == 422
    assert (await service.client.get(service.url("get_runner"))).json()["run_id"] == before[
        "run_id"
    ]


async def test_reset_when_seed_at_sqlite_bound_then_new_run(service: Any) -> None:
    before = (await service.client.get(service.url("get_runner"))).json()
    response = await service.client.post(
        service.url("reset"), json={"scenario": before["scenario"], "seed": 2**63 - 1}
    )
    assert response.status_code == 200
    assert response.json()["seed"] == 2**63 - 1


@pytest.mark.parametrize("value", [True, False, "0.5", None, [0.5], {"v": 1}])
async def test_motivation_when_not_a_json_number_then_422_and_unchanged(
    service: Any, value: Any
) -> None:
    goals = (await service.client.get(service.url("list_goals"))).json()
    url = service.url("update_goal", goal_id=goals[0]["id"])
    response = await service.client.patch(url, json={"motivation": value})
    assert response.status_code == 422
    assert (await service.client.get(service.url("list_goals"))).json() == goals


@pytest.mark.parametrize("value", [0, 1, 0.25])
async def test_motivation_when_number_0_to_1_then_set(service: Any, value: Any) -> None:
    goals = (await service.client.get(service.url("list_goals"))).json()
    url = service.url("update_goal", goal_id=goals[0]["id"])
    response = await service.client.patch(url, json={"motivation": value})
    assert response.status_code == 200
    assert response.json()["motivation"] == value


@pytest.mark.parametrize("rate", [5e-324, 0.09, 0, -1, 1000.5, 1e308, True, "10"])
async def test_tick_rate_when_outside_0_1_to_1000_or_not_number_then_422(
    service: Any, rate: Any
) -> None:
    response = await service.client.patch(service.url("update_runner"), json={"tick_rate": rate})
    assert response.status_code == 422
    assert (await service.client.get(service.url("get_runner"))).json()["tick_rate"] == 50.0


@pytest.mark.parametrize("rate", [0.1, 1, 1000])
async def test_tick_rate_when_in_range_then_set(service: Any, rate: float) -> None:
    response = await service.client.patch(service.url("update_runner"), json={"tick_rate": rate})
    assert response.status_code == 200
    assert response.json()["tick_rate"] == rate


def test_settings_when_tick_rate_below_minimum_then_rejected() -> None:
    with pytest.raises(ValueError, match="tick_rate"):
        Settings(tick_rate=5e-324)


async def test_body_when_deeply_nested_json_then_4xx_not_500(service: Any) -> None:
    body = b'{"tick_rate": ' + b"[" * 20_000 + b"]" * 20_000 + b"}"
    response = await service.client.patch(service.url("update_runner"), content=body, headers=JSON)
    assert 400 <= response.status_code < 500


# --- the docs page, offline ---------------------------------------------------------


async def test_docs_when_opened_then_swagger_ui_from_local_files_with_nonce(service: Any) -> None:
    response = await service.client.get("/docs")
    assert response.status_code == 200
    html = response.text
    assert "/static/vendor/swagger-ui/swagger-ui-bundle.js" in html
    assert "/static/vendor/swagger-ui/swagger-ui.css" in html
    assert "cdn." not in html and "https://" not in html
    csp = response.headers["content-security-policy"]
    nonce = csp.split("'nonce-")[1].split("'")[0]
    assert f'<script nonce="{nonce}">' in html
    assert "<script>" not in html
    assert "frame-ancestors 'none'" in csp
    other = (await service.client.get("/docs")).headers["content-security-policy"]
    assert other != csp  # a fresh nonce per response
    for asset in ("swagger-ui-bundle.js", "swagger-ui.css"):
        got = await service.client.get(f"/static/vendor/swagger-ui/{asset}")
        assert got.status_code == 200 and len(got.content) > 100_000
    assert (await service.client.get("/redoc")).status_code == 404
