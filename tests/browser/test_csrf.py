"""Cross-site request forgery in real Chromium (issue 8): another origin changes nothing.

A second tiny server on another 127.0.0.1 port serves an attacker's page. Opened in
headless Chromium, it auto-submits forms (``text/plain`` and urlencoded, into a hidden
frame) that would cancel a goal and resume the paused runner, and fires
``fetch(..., {mode: "no-cors"})`` at the pause/resume/step commands, as in the attack
the issue reports. The service must refuse every one of them (the browser sends the
attacker's ``Origin``; the bodies are not JSON) and the goal and the runner must be
exactly as before. The GUI itself, on the service's own origin, still steers the robot.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import expect

pytestmark = pytest.mark.browser

ATTACK_REQUESTS = 5
"""Requests the attacker's page sends to the service (two forms, three fetches)."""


def attacker_page(target: str, goal_id: int) -> str:
    """The attacker's HTML: forms submitted into a hidden frame, and no-cors fetches."""
    return f"""<!doctype html>
<html><head><title>cute cats</title></head><body>
<iframe name="sink" style="display:none"></iframe>
<iframe name="sink2" style="display:none"></iframe>
<form id="cancel" method="POST" target="sink" enctype="text/plain"
      action="{target}/api/goals/{goal_id}/cancel">
  <input name='{{"x":"' value='"}}'>
</form>
<form id="resume" method="POST" target="sink2" action="{target}/api/runner/resume">
  <input name="a" value="1">
</form>
<script>
  document.getElementById("cancel").submit();
  document.getElementById("resume").submit();
  for (const command of ["resume", "step", "pause"]) {{
    fetch("{target}/api/runner/" + command, {{
      method: "POST", mode: "no-cors", body: "{{}}",
    }}).catch(() => {{}});
  }}
</script>
</body></html>"""


class _Attacker(BaseHTTPRequestHandler):
    page = b""

    def do_GET(self) -> None:
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(self.page)))
        self.end_headers()
        self.wfile.write(self.page)

    def log_message(self, format: str, *args: Any) -> None:
        pass


@pytest.fixture
def attacker() -> Iterator[Any]:
    """``attacker(html) -> url``: serve `html` from another 127.0.0.1 port."""
    servers: list[ThreadingHTTPServer] = []

    def serve(html: str) -> str:
        handler = type("Handler", (_Attacker,), {"page": html.encode()})
        server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/"

    yield serve
    for server in servers:
        server.shutdown()
        server.server_close()


def test_csrf_when_other_origin_submits_forms_and_no_cors_fetches_then_nothing_changes(
    *,
    live_server: Any,
    browser: Any,
    open_page: Any,
    scenarios: Any,
    attacker: Any,
    screenshot_dir: Path,
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=20)
    server.api("POST", "/api/runner/pause", {})
    explore = server.goal("Explore")
    assert explore is not None and explore["status"] == "active"
    before = server.api("GET", "/api/runner")
    assert before["running"] is False

    url = attacker(attacker_page(server.url, explore["id"]))
    assert url.rsplit(":", 1)[1] != server.url.rsplit(":", 1)[1]

    answers: dict[tuple[str, str], int] = {}
    """(url, resource type) → status; 0 for a request the browser reports as failed (an
    opaque no-cors answer may surface that way)."""
    lock = threading.Lock()

    def on_response(response: Any) -> None:
        request = response.request
        if request.url.startswith(server.url + "/api/"):
            with lock:
                answers[(request.url, request.resource_type)] = response.status

    def on_failed(request: Any) -> None:
        if request.url.startswith(server.url + "/api/"):
            with lock:
                answers.setdefault((request.url, request.resource_type), 0)

    context = browser.new_context()
    page = context.new_page()
    page.on("response", on_response)
    page.on("requestfailed", on_failed)
    page.goto(url)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and len(answers) < ATTACK_REQUESTS:
        page.wait_for_timeout(100)
    page.wait_for_timeout(300)  # let a late answer replace a failure report
    page.screenshot(path=str(screenshot_dir / "csrf-attacker.png"))
    context.close()
    assert len(answers) == ATTACK_REQUESTS, answers
    assert set(answers.values()) <= {0, 403}, answers
    forms = [status for (_, kind), status in answers.items() if kind == "document"]
    assert forms == [403, 403], answers  # the forms' answers load in the frames: refused

    # Nothing changed: the goal is still active, the runner still paused at its tick.
    assert server.goal("Explore") == explore
    after = server.api("GET", "/api/runner")
    assert (after["running"], after["tick"]) == (False, before["tick"])
    assert server.api("GET", "/healthz")["error_count"] == 0

    # The GUI on the service's own origin still steers the robot (JSON bodies, same origin).
    gui = open_page(server.url + "/")
    expect(gui.locator("#runner-state")).to_have_text("paused")
    gui.locator("#btn-step").click()
    expect(gui.locator("#tick-number")).to_have_text(str(before["tick"] + 1))
    gui.locator("#btn-resume").click()
    expect(gui.locator("#runner-state")).to_have_text("running")
    gui.locator("#btn-pause").click()
    expect(gui.locator("#runner-state")).to_have_text("paused")


def test_docs_page_when_offline_then_swagger_ui_renders_from_vendored_files(
    live_server: Any, browser: Any, scenarios: Any, screenshot_dir: Path
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=5)
    context = browser.new_context()
    page = context.new_page()
    outside: list[str] = []
    problems: list[str] = []

    def only_local(route: Any) -> None:
        if route.request.url.startswith(server.url):
            route.continue_()
        else:
            outside.append(route.request.url)
            route.abort()

    page.route("**/*", only_local)
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda error: problems.append(str(error)))
    page.goto(server.url + "/docs")
    expect(page.locator(".swagger-ui .info .title")).to_contain_text("dbn", timeout=20_000)
    expect(page.locator(".opblock-summary-path", has_text="/api/goals").first).to_be_visible()
    page.screenshot(path=str(screenshot_dir / "docs.png"))
    context.close()
    assert outside == []
    assert not [p for p in problems if "Content Security Policy" in p or "Refused" in p]


def test_docs_page_when_try_it_out_on_a_bodiless_command_then_it_is_accepted(
    live_server: Any, browser: Any, scenarios: Any
) -> None:
    server = live_server(scenarios.kitchen(), tick_rate=5)
    server.api("POST", "/api/runner/pause", {})
    context = browser.new_context()
    page = context.new_page()
    page.goto(server.url + "/docs")
    block = page.locator("#operations-runner-resume_api_runner_resume_post")
    block.locator(".opblock-summary").click()
    block.locator("button.try-out__btn").click()
    with page.expect_response(lambda r: r.url.endswith("/api/runner/resume")) as answer:
        block.locator("button.execute").click()
    status = answer.value.status
    context.close()
    assert status == 200
    assert server.api("GET", "/api/runner")["running"] is True
