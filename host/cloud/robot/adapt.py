"""The robot's telemetry stream to /v1/adapt/{session} and the estimates that come back, on a background thread.

The loop calls `offer(sample)` (a deque append; the oldest sample goes when the queue is full)
and reads `latest` (an immutable CloudEstimates or None). The thread creates the session (PUT),
then every `batch_s` posts what has queued up and keeps the answer; on failure it backs off
(0.5 s doubling to 5 s) and keeps at most one batch to send again.
"""
from __future__ import annotations

import threading
import time
import uuid
from collections import deque
from dataclasses import dataclass

import httpx

from host.cloud.shared.control_wire import TELEMETRY_FIELDS, config_to_dict

MAX_BATCH = 1000


@dataclass(frozen=True)
class CloudEstimates:
    version: int
    a: tuple            # per wheel, per rule
    b: tuple
    dead_zone: tuple    # per wheel
    support: tuple      # per wheel, per rule: the data's weight against the prior's
    samples: int
    e_rms_m_s: tuple | None
    received_s: float   # time.monotonic()


def supported_b(estimates: CloudEstimates) -> list[float]:
    """Each wheel's b, the rules weighted by their support (the rules the data reached)."""
    out = []
    for b, w in zip(estimates.b, estimates.support):
        total = sum(w)
        out.append(sum(bi * wi for bi, wi in zip(b, w)) / total if total > 0 else sum(b) / len(b))
    return out


def estimates_of(answer: dict) -> CloudEstimates:
    wheels = answer["wheels"]
    return CloudEstimates(answer["version"], tuple(tuple(w["a"]) for w in wheels), tuple(tuple(w["b"]) for w in wheels),
                          tuple(w["dead_zone"] for w in wheels), tuple(tuple(w["support"]) for w in wheels),
                          answer["samples"],
                          tuple(answer["e_rms_m_s"]) if answer["e_rms_m_s"] else None, time.monotonic())


class AdaptStream:
    def __init__(self, url: str, robot, cfg, token: str | None = None, session: str | None = None,
                 batch_s: float = 0.5, queue_len: int = 4000, timeout_s: float = 5.0):
        self.session = session or f"robot-{uuid.uuid4().hex[:12]}"
        self.batch_s = batch_s
        self.queue: deque = deque(maxlen=queue_len)
        self.latest: CloudEstimates | None = None
        self.history: deque[CloudEstimates] = deque(maxlen=10_000)  # every answer, for reports
        self.counters = dict(offered=0, dropped=0, batches=0, samples_sent=0, failures=0)
        self.error: str | None = None
        self.stopping = False
        self._create = {"robot": robot.to_dict(), "controller": config_to_dict(cfg)}
        headers = {"authorization": f"Bearer {token}"} if token else {}
        self._http = httpx.Client(base_url=url.rstrip("/"), headers=headers,
                                  timeout=httpx.Timeout(timeout_s, connect=min(timeout_s, 2.0)))
        self._thread = threading.Thread(target=self._run, name="kiwi-cloud-adapt", daemon=True)

    # -- from the loop ------------------------------------------------------------------------
    def offer(self, sample: tuple) -> None:
        """(seq, t, v[3], u[3], s[3], e[3], h[3][R]) of one sample; never blocks."""
        if len(self.queue) == self.queue.maxlen:
            self.counters["dropped"] += 1
        self.queue.append(sample)
        self.counters["offered"] += 1

    # -- lifecycle ----------------------------------------------------------------------------
    def start(self) -> "AdaptStream":
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 3.0) -> None:
        self.stopping = True
        self._thread.join(timeout_s)
        self._http.close()

    def _post(self, method: str, path: str, body: dict) -> dict:
        response = self._http.request(method, path, json=body)
        if response.status_code not in (200, 201):
            raise RuntimeError(f"{method} {path}: HTTP {response.status_code}: {response.text[:160]}")
        return response.json()

    def _run(self) -> None:
        created, pending, backoff = False, None, 0.5
        next_at = time.monotonic()
        while not self.stopping:
            time.sleep(max(0.0, next_at - time.monotonic()))
            next_at = time.monotonic() + self.batch_s
            try:
                if not created:
                    self._keep(self._post("PUT", f"/v1/adapt/{self.session}", self._create))
                    created = True
                if pending is None:
                    pending = [self.queue.popleft() for _ in range(min(MAX_BATCH, len(self.queue)))]
                if pending:
                    body = {"first_seq": pending[0][0], **{k: [p[i + 1] for p in pending] for i, k in enumerate(TELEMETRY_FIELDS)}}
                    self._keep(self._post("POST", f"/v1/adapt/{self.session}", body))
                    self.counters["batches"] += 1
                    self.counters["samples_sent"] += len(pending)
                pending, backoff, self.error = None, 0.5, None
            except (httpx.HTTPError, RuntimeError, ValueError, KeyError) as exc:
                self.counters["failures"] += 1
                self.error = f"{type(exc).__name__}: {exc}"[:200]
                if "HTTP 404" in self.error:
                    created = False  # the service restarted: a new session, from the nominal model
                next_at = time.monotonic() + backoff
                backoff = min(5.0, 2 * backoff)

    def _keep(self, answer: dict) -> None:
        # Answers come in order on this one thread, so each is the newest; version 0 is the nominal
        # model (no data yet), which the robot already has.
        estimates = estimates_of(answer)
        self.history.append(estimates)
        if estimates.version > 0:
            self.latest = estimates
