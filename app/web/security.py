"""Who may use the service, and what a request must look like to change anything (issue 8).

**Access.** On a loopback bind (127.0.0.0/8, ::1, ``localhost``) the service is open, as
only this machine can reach it (``DBN_REQUIRE_TOKEN=true`` closes it too, for a machine
shared with other users). On any other bind every request needs the access token,
except `OPEN_PATHS`: ``Authorization: Bearer <token>`` (REST clients) or the HttpOnly,
``SameSite=Strict`` cookie that ``GET /login?token=<token>`` sets before redirecting to
``/`` (the GUI, its event stream included). The token is ``DBN_TOKEN`` when set, else one
generated at first start: the store keeps only its SHA-256 (table ``access_tokens``) and
the token is printed once, as a login URL. Tokens are compared as SHA-256 digests with
`hmac.compare_digest` (constant time); a request without a valid one gets 401.

**CSRF and DNS rebinding.** A state-changing request (POST, PATCH, PUT, DELETE) must say
``Content-Type: application/json`` (415 otherwise; a cross-site form or a
``fetch(..., {mode: "no-cors"})`` cannot send that type without a CORS preflight, which
this service never grants) and must come from this origin: an ``Origin`` header, when
present, must equal the request's own scheme and host, and ``Sec-Fetch-Site:
cross-site`` is refused (403). `TrustedHosts` (wired in `app.web.app`) serves only the
Host names of `Settings.trusted_hosts`, so a rebound DNS name gets 400.

Every refusal here is an RFC 9457 problem (``application/problem+json``, `app.web.errors`).

**Limits.** A body larger than ``max_body_bytes`` (64 KiB) gets 413 before anything
parses it: by its ``Content-Length``, and for a chunked body by counting while it is
read (the body of a state-changing request is read whole, up to the limit, before the
route sees it).

**Headers.** Every response carries `SECURITY_HEADERS` and, unless the route set its own
(the docs page does, with a nonce), `CONTENT_SECURITY_POLICY`: scripts from this origin
only, no inline script, no framing.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Final
from urllib.parse import quote

from sqlalchemy.orm import Session, sessionmaker
from starlette.datastructures import Headers
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.settings import Settings
from app.store import access as stored
from app.web.errors import PROBLEM_MEDIA_TYPE, problem_body

TOKEN_COOKIE: Final = "dbn_token"
"""The cookie the GUI's login sets (HttpOnly, SameSite=Strict)."""
OPEN_PATHS: Final = frozenset({"/login", "/healthz"})
"""Paths served without a token: the login itself and the liveness probe."""
STATE_CHANGING: Final = frozenset({"POST", "PATCH", "PUT", "DELETE"})
CONTENT_SECURITY_POLICY: Final = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "frame-ancestors 'none'; form-action 'self'"
)
SECURITY_HEADERS: Final = (
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (b"cross-origin-resource-policy", b"same-origin"),
)


def hash_token(token: str) -> str:
    """SHA-256 of a token, hex: what the store keeps and what is compared."""
    return hashlib.sha256(token.encode("utf-8", errors="surrogatepass")).hexdigest()


def new_token() -> str:
    """A fresh random token (32 bytes, URL-safe)."""
    return secrets.token_urlsafe(32)


@dataclass
class AccessGate:
    """Whether a token is needed and which one; configured by the lifespan.

    Until `configure` runs, a service that needs a token admits nobody (fail closed).
    """

    open: bool
    token_sha256: str | None = None

    def configure(self, token_sha256: str | None) -> None:
        self.token_sha256 = token_sha256

    def admits(self, token: str | None) -> bool:
        """Whether `token` is the access token (always True for an open service)."""
        if self.open:
            return True
        if token is None or self.token_sha256 is None:
            return False
        return hmac.compare_digest(hash_token(token), self.token_sha256)


def resolve_token(settings: Settings, sessions: sessionmaker[Session]) -> tuple[str | None, str]:
    """(SHA-256 of the token in force, the new token or "") for a service needing one.

    ``DBN_TOKEN`` wins; else the stored token; else a new one is made and stored, and
    returned once so that it can be printed.
    """
    if settings.token is not None:
        return hash_token(settings.token.get_secret_value()), ""
    with sessions.begin() as session:
        existing = stored.stored_token_hash(session)
        if existing is not None:
            return existing, ""
        token = new_token()
        stored.store_token_hash(session, hash_token(token))
    return hash_token(token), token


def replace_token(sessions: sessionmaker[Session]) -> str:
    """Make and store a new token (the old one stops working); returns it to be printed."""
    token = new_token()
    with sessions.begin() as session:
        stored.store_token_hash(session, hash_token(token))
    return token


def login_url(base_url: str, token: str) -> str:
    """The URL that logs a browser in: ``<base>login?token=<token>``."""
    return f"{base_url.rstrip('/')}/login?token={quote(token, safe='')}"


def access_mode(settings: Settings) -> str:
    """The mode in words, for the start-up line."""
    if settings.open_access:
        return "open access (loopback bind, no token)"
    return "token required (Authorization: Bearer, or the login URL for the GUI)"


def presented_token(headers: Headers) -> str | None:
    """The token a request carries: its Bearer authorization, else the login cookie."""
    authorization = headers.get("authorization", "")
    scheme, _, value = authorization.partition(" ")
    if scheme.lower() == "bearer" and value.strip():
        return value.strip()
    for part in headers.get("cookie", "").split(";"):
        name, _, value = part.strip().partition("=")
        if name == TOKEN_COOKIE and value:
            return value
    return None


def _same_origin(origin: str, scope: Scope, headers: Headers) -> bool:
    scheme = str(scope.get("scheme", "http")).lower()
    host = headers.get("host", "").lower()
    return bool(host) and origin.lower().rstrip("/") == f"{scheme}://{host}"


def _media_type(headers: Headers) -> str:
    return headers.get("content-type", "").split(";", 1)[0].strip().lower()


async def _refuse(
    send: Send,
    status: int,
    message: str,
    extra: Iterable[tuple[bytes, bytes]] = (),
    *,
    scope: Scope | None = None,
) -> None:
    instance = None if scope is None else str(scope.get("path", ""))[:200]
    body = json.dumps(problem_body(status, message, instance=instance)).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", PROBLEM_MEDIA_TYPE.encode()),
                (b"content-length", str(len(body)).encode()),
                *extra,
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


def _host_name(header: str) -> str:
    """The name of a Host header, without its port (an IPv6 literal keeps its brackets)."""
    value = header.strip().lower()
    if value.startswith("["):
        return value[: value.find("]") + 1] if "]" in value else value
    return value.rsplit(":", 1)[0] if value.count(":") == 1 else value


class TrustedHosts:
    """ASGI middleware: answer only requests whose Host is one of `hosts` (400 problem
    otherwise); ``*`` allows any, ``*.example.org`` any subdomain of example.org."""

    def __init__(self, app: ASGIApp, *, hosts: Iterable[str]) -> None:
        self.app = app
        self.hosts = [host.lower() for host in hosts]

    def allows(self, name: str) -> bool:
        return any(
            pattern in ("*", name) or (pattern.startswith("*.") and name.endswith(pattern[1:]))
            for pattern in self.hosts
        )

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        name = _host_name(Headers(scope=scope).get("host", ""))
        if not self.allows(name):
            shown = name[:80] or "(none)"
            await _refuse(
                send,
                400,
                f"the Host {shown!r} is not a name this service answers to "
                "(DBN_ALLOWED_HOSTS lists them)",
                scope=scope,
            )
            return
        await self.app(scope, receive, send)


class RequestGuard:
    """ASGI middleware: token, CSRF (content type, origin) and body-size checks."""

    def __init__(self, app: ASGIApp, *, gate: AccessGate, max_body_bytes: int) -> None:
        self.app = app
        self.gate = gate
        self.max_body_bytes = max_body_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = Headers(scope=scope)
        method = str(scope["method"]).upper()
        if scope["path"] not in OPEN_PATHS and not self.gate.admits(presented_token(headers)):
            await _refuse(
                send,
                401,
                "a token is required: send 'Authorization: Bearer <token>' or open the "
                "login URL printed when the service started",
                [(b"www-authenticate", b"Bearer")],
                scope=scope,
            )
            return
        declared = headers.get("content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.max_body_bytes):
            await _refuse(
                send,
                413,
                f"the request body may hold at most {self.max_body_bytes} bytes",
                scope=scope,
            )
            return
        if method in STATE_CHANGING:
            origin = headers.get("origin")
            if headers.get("sec-fetch-site", "").lower() == "cross-site" or (
                origin is not None and not _same_origin(origin, scope, headers)
            ):
                await _refuse(
                    send, 403, "a request from another site may not change anything", scope=scope
                )
                return
            if _media_type(headers) != "application/json":
                await _refuse(
                    send,
                    415,
                    "a request that changes something must be JSON "
                    "('Content-Type: application/json'; send {} when there is nothing to say)",
                    scope=scope,
                )
                return
            body = await self._read_body(receive)
            if body is None:
                await _refuse(
                    send,
                    413,
                    f"the request body may hold at most {self.max_body_bytes} bytes",
                    scope=scope,
                )
                return
            receive = _replay(body, receive)
        await self.app(scope, receive, send)

    async def _read_body(self, receive: Receive) -> bytes | None:
        """The whole body, or None as soon as it grows past the limit."""
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return b"".join(chunks)  # disconnected: the app sees an empty body
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body_bytes:
                return None
            chunks.append(chunk)
            if not message.get("more_body", False):
                return b"".join(chunks)


def _replay(body: bytes, receive: Receive) -> Receive:
    """A `receive` that hands the app the buffered body first, then the real channel."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay


class SecurityHeaders:
    """ASGI middleware: the security headers on every response (errors included)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                names = {name.lower() for name, _ in headers}
                headers += [h for h in SECURITY_HEADERS if h[0] not in names]
                if b"content-security-policy" not in names:
                    headers.append((b"content-security-policy", CONTENT_SECURITY_POLICY.encode()))
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, with_headers)
