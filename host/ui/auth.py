"""The page's token, as the cloud service's bearer token but reachable by a browser: header, ?token= or cookie."""
from __future__ import annotations

import hmac
import urllib.parse

COOKIE = "kiwi_ui_token"
MIN_TOKEN_CHARS = 16


def _given(scope) -> list[bytes]:
    """Every token the request offers: Authorization: Bearer, the ?token= query, the cookie."""
    found = []
    for key, value in scope.get("headers", []):
        if key == b"authorization" and value.startswith(b"Bearer "):
            found.append(value[7:])
        elif key == b"cookie":
            for part in value.split(b";"):
                name, _, token = part.strip().partition(b"=")
                if name == COOKIE.encode():
                    found.append(urllib.parse.unquote_to_bytes(token))
    for name, token in urllib.parse.parse_qsl(scope.get("query_string", b"").decode("latin-1")):
        if name == "token":
            found.append(token.encode())
    return found


class TokenAuth:
    """With a token set, every request and WebSocket needs it (else 401, or close 1008). A page
    opened with ?token= gets it as a same-site, HTTP-only cookie, so its assets and its
    WebSocket carry it without the token in any script."""

    def __init__(self, app, token: str | None):
        self.app = app
        self.token = token.encode() if token else None

    async def __call__(self, scope, receive, send):
        if self.token is None or scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        if any(hmac.compare_digest(t, self.token) for t in _given(scope)):
            if scope["type"] == "http":
                return await self.app(scope, receive, _with_cookie(send, self.token))
            return await self.app(scope, receive, send)
        if scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": "missing or wrong token"})
            return
        body = b"missing or wrong token: open the address kiwi ui printed (it ends in ?token=...)\n"
        await send({"type": "http.response.start", "status": 401,
                    "headers": [(b"content-type", b"text/plain"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


def _with_cookie(send, token: bytes):
    cookie = f"{COOKIE}={urllib.parse.quote(token.decode())}; HttpOnly; SameSite=Strict; Path=/".encode()

    async def cookie_send(message):
        if message["type"] == "http.response.start":
            message = dict(message, headers=[*message.get("headers", []), (b"set-cookie", cookie)])
        await send(message)
    return cookie_send
