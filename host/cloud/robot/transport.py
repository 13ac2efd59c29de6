"""The client's HTTP calls (httpx): conditional roadmap fetches and obstacle reports, with hard timeouts."""
from __future__ import annotations

import json
import re
import urllib.parse
from dataclasses import dataclass

import httpx

from host.cloud.shared.wire import MAX_PAYLOAD_BYTES


def service_url_problem(url: str) -> str | None:
    """Why url cannot be a service's address (http[s]://HOST[:PORT][/PATH]), or None: checked before
    anything waits on the network, so that a typo is one line at once and not a run without its cloud."""
    expected = "expected http://HOST[:PORT] or https://HOST[:PORT]"
    try:
        parts = urllib.parse.urlsplit(url)
        port = parts.port
    except ValueError as exc:
        return f"port out of range 1-65535 ({exc})" if "port" in str(exc).lower() else f"not a service URL ({exc})"
    if parts.scheme not in ("http", "https"):
        return f"not a service URL ({expected})"
    if not parts.hostname:
        return f"names no host ({expected})"
    if not re.fullmatch(r"[A-Za-z0-9._~%:-]+", parts.hostname):
        return f"the host {parts.hostname!r} is no host name or address"
    if port == 0:
        return "port 0 is no service's port (1-65535)"
    if parts.query or parts.fragment:
        return "a service URL has no query or fragment (http://HOST[:PORT][/PATH])"
    return None


class TransportError(Exception):
    """The service could not be reached or answered out of protocol; `reason` names a counter."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


@dataclass(frozen=True)
class Fetched:
    status: int                # 200 (new body), 304 (unchanged), 503 (not computed yet), 404 (no such map)
    body: bytes
    etag: str | None


class HttpTransport:
    def __init__(self, base_url: str, token: str | None, timeout_s: float):
        headers = {"authorization": f"Bearer {token}"} if token else {}
        self.client = httpx.Client(base_url=base_url.rstrip("/"), headers=headers,
                                   timeout=httpx.Timeout(timeout_s, connect=min(timeout_s, 2.0)))

    def close(self) -> None:
        self.client.close()

    def _send(self, method: str, path: str, **kwargs) -> tuple[int, httpx.Headers, bytes]:
        try:
            with self.client.stream(method, path, **kwargs) as response:
                body = bytearray()
                for chunk in response.iter_bytes():
                    body += chunk
                    if len(body) > MAX_PAYLOAD_BYTES:  # a runaway answer is not read to the end
                        raise TransportError("too_large", f"{method} {path}: more than {MAX_PAYLOAD_BYTES} bytes")
                return response.status_code, response.headers, bytes(body)
        except httpx.HTTPError as exc:
            raise TransportError("network", f"{method} {path}: {type(exc).__name__}: {exc}") from None

    def fetch_roadmap(self, map_id: str, etag: str | None) -> Fetched:
        headers = {"if-none-match": etag} if etag else {}
        status, response_headers, body = self._send("GET", f"/v1/maps/{map_id}/roadmap", headers=headers)
        if status == 401:
            raise TransportError("unauthorised", "the service refused the token")
        if status not in (200, 304, 404, 503):
            raise TransportError("http_error", f"GET roadmap: HTTP {status}")
        return Fetched(status, body, response_headers.get("etag"))

    def post_obstacles(self, map_id: str, circles: list[dict], segments: list[dict]) -> dict:
        status, _, body = self._send("POST", f"/v1/maps/{map_id}/obstacles",
                                     json={"circles": circles, "segments": segments})
        if status == 401:
            raise TransportError("unauthorised", "the service refused the token")
        if status != 200:
            raise TransportError("http_error", f"POST obstacles: HTTP {status}")
        try:
            ack = json.loads(body)
            version = ack["map_version"]
        except (ValueError, KeyError, TypeError):
            raise TransportError("bad_ack", "POST obstacles: the answer is not an acknowledgement") from None
        if not isinstance(version, int) or isinstance(version, bool) or version < 1:
            raise TransportError("bad_ack", "POST obstacles: the acknowledged map version is not a positive integer")
        return ack
