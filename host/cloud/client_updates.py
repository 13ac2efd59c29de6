"""The client's WebSocket listener: a roadmap notice from the service wakes the network thread at once."""
from __future__ import annotations

import threading
import time

from websockets.exceptions import WebSocketException
from websockets.sync.client import connect


class UpdateListener:
    """Optional: without it the network thread still polls; with it new roadmaps arrive within a round trip."""

    def __init__(self, url: str, map_id: str, token: str | None, wake: threading.Event, counters: dict):
        self.ws_url = url.replace("http://", "ws://", 1).replace("https://", "wss://", 1) + \
            f"/v1/maps/{map_id}/updates"
        self.headers = {"authorization": f"Bearer {token}"} if token else {}
        self.wake, self.counters = wake, counters
        self.stopping = False

    def run(self) -> None:
        backoff_s = 0.5
        while not self.stopping:
            try:
                with connect(self.ws_url, additional_headers=self.headers, open_timeout=3.0, close_timeout=1.0,
                             max_size=64 * 1024) as ws:
                    backoff_s = 0.5
                    while not self.stopping:
                        try:
                            ws.recv(timeout=0.5)
                        except TimeoutError:
                            continue
                        self.counters["ws_notices"] += 1
                        self.wake.set()
            except (OSError, WebSocketException, TimeoutError):
                pass
            # Sleep in short steps so stop() is not held up by a long backoff.
            until = time.monotonic() + backoff_s
            while not self.stopping and time.monotonic() < until:
                time.sleep(0.1)
            backoff_s = min(5.0, backoff_s * 2)
