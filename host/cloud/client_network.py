"""The client's network thread: polls the roadmap (conditional GET), sends reports, backs off when down."""
from __future__ import annotations

import random
import threading
import time
from collections import deque

from host.cloud.transport import HttpTransport, TransportError
from host.cloud.wire import WireError, decode_roadmap

_BATCH = 100  # the service's per-request cap on reported items


class NetworkWorker:
    def __init__(self, transport: HttpTransport, map_id: str, planning, counters: dict, poll_s: float,
                 backoff_min_s: float, backoff_max_s: float):
        self.transport, self.map_id, self.planning, self.counters = transport, map_id, planning, counters
        self.poll_s, self.backoff_min_s, self.backoff_max_s = poll_s, backoff_min_s, backoff_max_s
        self.outbox: deque = deque()
        self.wake = threading.Event()
        self.stopping = False
        self.etag: str | None = None
        self.version_key: tuple[int, int] | None = None
        self.map_version: int | None = None
        self.contact_at: float | None = None   # last time the service confirmed our roadmap is its latest
        self.connected = False
        self.backoff_s = 0.0
        self._jitter = random.Random()

    def run(self) -> None:
        while not self.stopping:
            try:
                self._send_reports()
                self._poll()
                self.connected, self.backoff_s = True, 0.0
                wait = self.poll_s
            except TransportError as exc:
                self.connected = False
                self.counters[exc.reason if exc.reason in self.counters else "network"] += 1
                self.backoff_s = min(self.backoff_max_s, max(self.backoff_min_s, 2.0 * self.backoff_s))
                wait = self.backoff_s * self._jitter.uniform(0.8, 1.2)  # robots do not return in lockstep
            self.wake.wait(wait)
            self.wake.clear()

    def _send_reports(self) -> None:
        while self.outbox:
            batch = [self.outbox[i] for i in range(min(_BATCH, len(self.outbox)))]
            circles = [dict(zip(("x_m", "y_m", "radius_m"), o.values)) for o in batch if o.kind == "circle"]
            segments = [dict(zip(("x1_m", "y1_m", "x2_m", "y2_m"), o.values)) for o in batch if o.kind == "segment"]
            ack = self.transport.post_obstacles(self.map_id, circles, segments)
            for _ in batch:
                self.outbox.popleft()
            self.counters["reports_sent"] += len(batch)
            self.map_version = max(self.map_version or 0, ack["map_version"])
            self.planning.inbox.put(("acked", [o.ident for o in batch], ack["map_version"]))

    def _poll(self) -> None:
        fetched = self.transport.fetch_roadmap(self.map_id, self.etag if self.version_key else None)
        if fetched.status == 304:
            self.counters["not_modified"] += 1
            self.contact_at = time.monotonic()
        elif fetched.status == 503:
            self.counters["not_ready"] += 1
        elif fetched.status == 404:
            self.counters["map_missing"] += 1
        else:
            self._accept(fetched.body, fetched.etag)

    def _accept(self, body: bytes, etag: str | None) -> None:
        try:
            message = decode_roadmap(body, self.map_id)
        except WireError as exc:
            self.counters["refused"] += 1
            self.counters[f"refused_{exc.reason}"] = self.counters.get(f"refused_{exc.reason}", 0) + 1
            return
        if self.version_key is not None and message.version_key < self.version_key:
            # Older than what we hold (a rolled-back or confused service): never go backwards.
            self.counters["refused"] += 1
            self.counters["refused_wrong_version"] += 1
            return
        self.contact_at = time.monotonic()
        if message.version_key == self.version_key:
            self.counters["not_modified"] += 1
            return
        self.version_key, self.etag = message.version_key, etag
        self.map_version = max(self.map_version or 0, message.map_version)
        self.counters["roadmaps_accepted"] += 1
        self.planning.inbox.put(("roadmap", message))
