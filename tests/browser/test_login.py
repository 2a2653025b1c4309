"""The GUI behind a token, in real Chromium (issue 8): the printed login URL logs in.

`dbn serve` with ``DBN_REQUIRE_TOKEN=true`` (token mode on loopback, as a non-loopback
bind would have it) generates a token at first start and prints its login URL once. A
browser without it gets 401 everywhere; after opening the login URL it holds only an
HttpOnly cookie (no script can read it) and the pages work, the live event stream too.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import expect

pytestmark = pytest.mark.browser

LOGIN = re.compile(r"log in once at (http://\S+/login\?token=(\S+))")


def test_login_when_token_required_then_login_url_opens_the_live_gui(
    live_server: Any, browser: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=5, env={"DBN_REQUIRE_TOKEN": "true"})
    log = server.log.read_text(encoding="utf-8")
    assert "token required" in log
    match = LOGIN.search(log)
    assert match is not None, log[-2000:]
    login_url, token = match.group(1), match.group(2)
    assert login_url.startswith(server.url + "/login?token=")

    assert httpx.get(server.url + "/api/goals").status_code == 401
    bearer = {"Authorization": f"Bearer {token}"}
    assert httpx.get(server.url + "/api/goals", headers=bearer).status_code == 200

    context = browser.new_context()
    page = context.new_page()
    refused = page.goto(server.url + "/")
    assert refused is not None and refused.status == 401
    page.goto(server.url + "/login?token=wrong")
    assert "wrong or missing token" in page.content()

    page.goto(login_url)
    assert page.url == server.url + "/"
    expect(page.locator("#live-status")).to_have_attribute("data-state", "open")
    first = int(page.locator("#tick-number").text_content() or "0")
    expect(page.locator("#tick-number")).not_to_have_text(str(first), timeout=20_000)
    cookies = context.cookies()
    assert [(c["name"], c["httpOnly"], c["sameSite"]) for c in cookies] == [
        ("dbn_token", True, "Strict")
    ]
    assert page.evaluate("() => document.cookie") == ""
    page.locator("#btn-pause").click()
    expect(page.locator("#runner-state")).to_have_text("paused")
    page.screenshot(path=str(screenshot_dir / "login-goals.png"))
    context.close()
    status = httpx.get(server.url + "/api/runner", headers=bearer).json()
    assert status["running"] is False
