"""Pure ASGI middleware: injected latency, bearer-token auth, request-body limit, per-request timeout."""
from __future__ import annotations

import asyncio
import hmac
import json


async def _send_json(send, status: int, detail: str, headers: list | None = None) -> None:
    body = json.dumps({"detail": detail}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                            *(headers or [])]})
    await send({"type": "http.response.body", "body": body})


async def close_websocket(receive, send, reason: str) -> None:
    """Accepts, then closes with 1008 (policy violation), as docs/cloud.md says.

    Closing before the accept would refuse the handshake with HTTP 403 instead, which a browser's
    WebSocket reports as a bare error without any reason; after the accept the client reads the code.
    """
    if (await receive())["type"] != "websocket.connect":
        return
    await send({"type": "websocket.accept"})
    await send({"type": "websocket.close", "code": 1008, "reason": reason[:120]})


def _header(scope, name: bytes) -> bytes | None:
    for key, value in scope.get("headers", []):
        if key == name:
            return value
    return None


class InjectedLatency:
    """Test/dev: holds every HTTP response (and a WebSocket's accept) back by `delay_s`."""

    def __init__(self, app, delay_s: float):
        self.app, self.delay_s = app, delay_s

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket") or self.delay_s <= 0:
            return await self.app(scope, receive, send)
        delayed = False

        async def late_send(message):
            nonlocal delayed
            if not delayed and message["type"] in ("http.response.start", "websocket.accept", "websocket.close"):
                delayed = True
                await asyncio.sleep(self.delay_s)
            await send(message)

        await self.app(scope, receive, late_send)


class BearerAuth:
    """With a token set, every request needs `Authorization: Bearer TOKEN`, else 401 (WebSocket: close 1008)."""

    def __init__(self, app, token: str | None):
        self.app = app
        self.expected = f"Bearer {token}".encode() if token else None

    async def __call__(self, scope, receive, send):
        if self.expected is None or scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        given = _header(scope, b"authorization") or b""
        if hmac.compare_digest(given, self.expected):
            return await self.app(scope, receive, send)
        if scope["type"] == "websocket":
            await close_websocket(receive, send, "missing or wrong bearer token")
            return
        # The connection ends with the refusal: one without the token must not stay open to hold a place.
        await _send_json(send, 401, "missing or wrong bearer token (send Authorization: Bearer TOKEN)",
                         [(b"www-authenticate", b"Bearer"), (b"connection", b"close")])


class BodyLimit:
    """Refuses request bodies over `max_bytes` with 413, whether announced by Content-Length or streamed."""

    def __init__(self, app, max_bytes: int):
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = _header(scope, b"content-length")
        too_big = f"request body larger than {self.max_bytes} bytes"
        if length is not None and (not length.isdigit() or int(length) > self.max_bytes):
            return await _send_json(send, 413, too_big)
        seen = 0
        refused = False

        async def counted_receive():
            nonlocal seen, refused
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes and not refused:
                    refused = True
                    await _send_json(send, 413, too_big)
                    # The app sees the client go away; whatever it answers then is dropped below.
                    return {"type": "http.disconnect"}
            return message

        async def guarded_send(message):
            if not refused:
                await send(message)

        try:
            await self.app(scope, counted_receive, guarded_send)
        except Exception:
            if not refused:
                raise


class RequestTimeout:
    """Ends any HTTP request that takes longer than `timeout_s` (a slow upload included) with 503."""

    def __init__(self, app, timeout_s: float):
        self.app, self.timeout_s = app, timeout_s

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = False

        async def tracking_send(message):
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await asyncio.wait_for(self.app(scope, receive, tracking_send), self.timeout_s)
        except asyncio.TimeoutError:
            if not started:
                await _send_json(send, 503, f"request took longer than {self.timeout_s:g} s")
        except asyncio.CancelledError:
            # uvicorn cancels what still runs when a stop's grace period ends (a trickled upload, say).
            # This is the request's own task and nothing awaits it: a 503 instead of a logged traceback.
            if not started:
                try:
                    await _send_json(send, 503, "the service is shutting down; retry")
                except Exception:  # the connection is already gone: nothing to tell
                    pass
