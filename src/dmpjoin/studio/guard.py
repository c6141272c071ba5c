"""The studio's guard: who may ask, how much, how slowly, and the headers of every answer.

Every request, in :class:`Guard`, before any route runs:

* the ``Host`` header must name this server (``127.0.0.1:PORT`` or ``localhost:PORT``):
  no DNS rebinding; an ``Origin`` header, when sent, must be this server: no
  cross-site requests;
* the random token of the printed URL is required, as the ``token`` query parameter or
  the ``X-Studio-Token`` header (the page sends the header);
* request bodies are limited (``MAX_BODY`` bytes; an archive import ``MAX_ARCHIVE``),
  by ``Content-Length`` and while reading, and must arrive within ``BODY_TIMEOUT``
  seconds (else 408);
* every answer, refusals included, carries :data:`SECURITY_HEADERS`: a
  Content-Security-Policy that allows only this server's own scripts, styles and
  requests and no framing (``frame-ancestors 'none'``, and ``X-Frame-Options: DENY``),
  ``Referrer-Policy: no-referrer`` (the token is in the URL) and ``nosniff``.

Every connection, in :func:`protocol` (an asyncio protocol around uvicorn's h11 one,
with two limits, for clients with and without the token alike): at most
``MAX_CONNECTIONS`` open at once (more are answered 503 and closed), and the headers
of each request must be complete within ``HEADER_TIMEOUT`` seconds of the connection
opening or of the previous answer (else 408 and closed).
"""

from __future__ import annotations

import asyncio
import collections
import json
import secrets
import time
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any
from urllib.parse import parse_qs

from .records import LIMITS

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

#: Largest request body (bytes): a sample of 12 strokes of 20 000 points fits.
MAX_BODY = 8 * 2**20
#: Largest project archive upload (bytes).
MAX_ARCHIVE = LIMITS.archive
#: Seconds a request's body may take to arrive, all of it.
BODY_TIMEOUT = 30.0
#: Seconds a request's headers may take, from the connection or the previous answer.
HEADER_TIMEOUT = 10.0
#: Connections open at once; more are answered 503 and closed.
MAX_CONNECTIONS = 64
#: Sent with every answer.
SECURITY_HEADERS: tuple[tuple[bytes, bytes], ...] = (
    (
        b"content-security-policy",
        b"default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
        b"img-src 'self' data: blob:; connect-src 'self'; form-action 'self'; "
        b"base-uri 'none'; frame-ancestors 'none'",
    ),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-content-type-options", b"nosniff"),
)


class Guard:
    """ASGI middleware enforcing the Host, Origin, token, body-size and body-time rules
    and adding the security headers (module doc)."""

    def __init__(self, app: ASGIApp, token: str, port: int) -> None:
        self.app = app
        self.token = token
        self.port = port
        #: Reasons of the refused requests, the latest 100.
        self.refused: collections.deque[str] = collections.deque(maxlen=100)

    async def refuse(self, send: Send, status: int, reason: str) -> None:
        self.refused.append(reason)
        await json_answer(send, status, reason)

    def hosts(self) -> set[str]:
        return {f"127.0.0.1:{self.port}", f"localhost:{self.port}"}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "lifespan":
            await self.app(scope, receive, send)
            return
        if scope["type"] != "http":
            await self.refuse(send, 403, "only HTTP requests are served")
            return
        send = _with_security_headers(send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        if headers.get("host") not in self.hosts():
            await json_answer(
                send, 403, "unknown Host header (the studio answers only on its own address)"
            )
            return
        origin = headers.get("origin")
        if origin is not None and origin not in {f"http://{h}" for h in self.hosts()}:
            await self.refuse(send, 403, "cross-origin request refused")
            return
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        given = headers.get("x-studio-token") or (query.get("token") or [""])[0]
        if not secrets.compare_digest(given.encode(), self.token.encode()):
            await self.refuse(send, 403, "missing or wrong token: open the URL the studio printed")
            return
        limit = MAX_ARCHIVE if scope["path"] == "/api/import" else MAX_BODY
        length = headers.get("content-length")
        if length is not None and (not length.isdigit() or int(length) > limit):
            await _drain(receive, 8 * limit)
            await self.refuse(send, 413, f"request body larger than {limit} bytes")
            return
        received = 0
        deadline = time.monotonic() + BODY_TIMEOUT

        async def limited() -> Message:
            nonlocal received
            try:
                message = await asyncio.wait_for(receive(), max(deadline - time.monotonic(), 0))
            except TimeoutError:
                raise BodyRefused(
                    408, f"request body not received within {BODY_TIMEOUT:g} s"
                ) from None
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise BodyRefused(413, f"request body larger than {limit} bytes")
            return message

        try:
            await self.app(scope, limited, send)
        except BodyRefused as exc:  # read outside a route's own handling
            await json_answer(send, exc.status, str(exc))


class BodyRefused(Exception):
    """A request body refused while being read: ``status`` and the message to answer."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status


def _with_security_headers(send: Send) -> Send:
    async def sending(message: Message) -> None:
        if message["type"] == "http.response.start":
            names = {k.lower() for k, _ in message.get("headers", [])}
            extra = [(k, v) for k, v in SECURITY_HEADERS if k not in names]
            message = {**message, "headers": [*message.get("headers", []), *extra]}
        await send(message)

    return sending


async def _drain(receive: Receive, cap: int) -> None:
    """Read and drop a refused body (up to ``cap`` bytes), so the client gets the answer."""
    seen = 0
    while seen <= cap:
        message = await receive()
        if message["type"] != "http.request":
            return
        seen += len(message.get("body", b""))
        if not message.get("more_body", False):
            return


async def json_answer(send: Send, status: int, message: str) -> None:
    """Answer ``{"error": message}`` with ``status`` (from the middleware)."""
    body = json.dumps({"error": message}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


def _raw_answer(status: int, reason: str, message: str) -> bytes:
    """A whole HTTP/1.1 answer that closes the connection (for the protocol's refusals)."""
    body = json.dumps({"error": message}).encode()
    head = [
        f"HTTP/1.1 {status} {reason}",
        "content-type: application/json",
        f"content-length: {len(body)}",
        "connection: close",
        *(f"{k.decode()}: {v.decode()}" for k, v in SECURITY_HEADERS),
    ]
    return ("\r\n".join(head) + "\r\n\r\n").encode() + body


class _Observed:
    """A transport that tells its protocol wrapper when the server writes (an answer has
    started); everything else is the transport's own (the asyncio transport interface)."""

    def __init__(self, transport: asyncio.Transport, written: Callable[[], None]) -> None:
        self._transport = transport
        self._written = written

    def write(self, data: bytes | bytearray | memoryview) -> None:
        self._transport.write(data)
        self._written()

    def writelines(self, data: Any) -> None:
        self._transport.writelines(data)
        self._written()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._transport, name)


def protocol(
    max_connections: int = MAX_CONNECTIONS, header_timeout: float = HEADER_TIMEOUT
) -> type[asyncio.Protocol]:
    """uvicorn's h11 protocol inside a wrapper that adds a connection limit and a header
    timeout (module doc), for ``uvicorn.Config(http=...)``.

    The wrapper is an :class:`asyncio.Protocol` around uvicorn's, and sees only what
    asyncio's protocol and transport interfaces carry: the bytes each way. A request's
    headers are complete at the first blank line; the time for the next request's
    headers starts when the server writes its answer (browsers do not pipeline requests).
    """
    from uvicorn.protocols.http.h11_impl import H11Protocol

    open_now: set[asyncio.Protocol] = set()

    class Guarded(asyncio.Protocol):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            self.inner = H11Protocol(*args, **kwargs)
            self.transport: asyncio.Transport | None = None
            self.refused = False
            self.timer: asyncio.TimerHandle | None = None
            self.head = b""  # what has come of the headers being waited for

        def connection_made(self, transport: asyncio.BaseTransport) -> None:
            assert isinstance(transport, asyncio.Transport)
            if len(open_now) >= max_connections:
                self.refused = True
                transport.write(
                    _raw_answer(503, "Service Unavailable", "too many connections; try again")
                )
                # half-close and drop what the client still sends, then close: closing at
                # once with its request unread would reset the connection before it reads
                if transport.can_write_eof():
                    transport.write_eof()
                asyncio.get_running_loop().call_later(1.0, transport.close)
                return
            open_now.add(self)
            self.transport = transport
            self.inner.connection_made(_Observed(transport, self.answered))  # type: ignore[arg-type]
            self.wait_for_headers()

        def wait_for_headers(self) -> None:
            self.head = b""
            if self.timer is not None:
                self.timer.cancel()
            self.timer = asyncio.get_running_loop().call_later(header_timeout, self.too_slow)

        def answered(self) -> None:
            if self.timer is None and not self.refused:  # headers were complete
                self.wait_for_headers()

        def too_slow(self) -> None:
            self.timer = None
            transport = self.transport
            if transport is not None and not transport.is_closing():
                transport.write(
                    _raw_answer(
                        408,
                        "Request Timeout",
                        f"request headers not received within {header_timeout:g} s",
                    )
                )
                transport.close()

        def data_received(self, data: bytes) -> None:
            if self.refused:
                return
            if self.timer is not None:
                self.head = (self.head + data)[-(2**16) :]
                if b"\r\n\r\n" in self.head:
                    self.timer.cancel()
                    self.timer = None
            self.inner.data_received(data)

        def eof_received(self) -> None:
            if not self.refused:
                self.inner.eof_received()

        def pause_writing(self) -> None:
            if not self.refused:
                self.inner.pause_writing()

        def resume_writing(self) -> None:
            if not self.refused:
                self.inner.resume_writing()

        def connection_lost(self, exc: Exception | None) -> None:
            if self.refused:
                return
            open_now.discard(self)
            if self.timer is not None:
                self.timer.cancel()
                self.timer = None
            self.inner.connection_lost(exc)

    return Guarded
