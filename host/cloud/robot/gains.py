"""The robot's request for controller gains: one POST /v1/gains from a background thread, checked against its inputs.

    fetch = GainsFetch(url, robot, cfg).start()   # returns at once
    fetch.result                                   # None until an answer for exactly these inputs arrived
    fetch.wait(2.0)                                # outside the loop only
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import httpx

from host.cloud.shared.control_wire import config_to_dict, inputs_hash


@dataclass(frozen=True)
class CloudGains:
    gains: list               # [(k_int, k_err)] per rule, as PdcController takes them
    lyapunov_p: float         # P of (17) (scalar state)
    pdc_p: tuple
    inputs_sha256: str
    synthesis_s: float
    round_trip_s: float
    cached: bool


def request_gains(url: str, robot_dict: dict, cfg_dict: dict | None, token: str | None = None,
                  timeout_s: float = 10.0) -> dict:
    """One blocking POST /v1/gains; raises httpx errors, or RuntimeError with the service's one-line detail."""
    headers = {"authorization": f"Bearer {token}"} if token else {}
    body = {"robot": robot_dict} if cfg_dict is None else {"robot": robot_dict, "controller": cfg_dict}
    response = httpx.post(url.rstrip("/") + "/v1/gains", json=body, headers=headers, timeout=timeout_s)
    if response.status_code != 200:
        try:
            detail = response.json()["detail"]
        except (ValueError, KeyError, TypeError):
            detail = response.text[:200]
        raise RuntimeError(f"HTTP {response.status_code}: {detail}")
    return response.json()


class GainsFetch:
    """Asks until answered (backing off 0.5 s to 5 s on network errors); a 4xx answer ends it with `error`."""

    def __init__(self, url: str, robot, cfg, token: str | None = None, timeout_s: float = 10.0):
        self.url, self.token, self.timeout_s = url, token, timeout_s
        self.robot_dict, self.cfg_dict = robot.to_dict(), config_to_dict(cfg)
        self.expected = inputs_hash(robot, cfg)
        self.result: CloudGains | None = None   # replaced once, never mutated: the loop reads it without a lock
        self.error: str | None = None
        self.attempts = 0
        self.stopping = False
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="kiwi-cloud-gains", daemon=True)

    def start(self) -> "GainsFetch":
        self._thread.start()
        return self

    def stop(self) -> None:
        self.stopping = True

    def wait(self, timeout_s: float) -> CloudGains | None:
        self._done.wait(timeout_s)
        return self.result

    def _run(self) -> None:
        backoff = 0.5
        while not self.stopping:
            self.attempts += 1
            t0 = time.monotonic()
            try:
                answer = request_gains(self.url, self.robot_dict, self.cfg_dict, self.token, self.timeout_s)
            except httpx.HTTPError as exc:
                self.error = f"{type(exc).__name__}: {exc}"[:200]
            except RuntimeError as exc:
                self.error = str(exc)
                if not str(exc).startswith("HTTP 5"):
                    break  # the service says these inputs have no gains: asking again will not help
            else:
                if answer.get("inputs_sha256") != self.expected:
                    self.error = "the answer is for other inputs (hash mismatch)"
                    break
                self.result = CloudGains([tuple(k) for k in answer["pdc"]["gains"]], answer["lyapunov"]["p"][0][0],
                                         tuple(map(tuple, answer["pdc"]["p"])), answer["inputs_sha256"],
                                         answer["synthesis_s"], time.monotonic() - t0, answer["cached"])
                self.error = None
                break
            time.sleep(backoff)
            backoff = min(5.0, 2 * backoff)
        self._done.set()
