"""One direction of the emulated Bluetooth serial link: UART byte time, SPP latency, loss, corruption."""
from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass

BITS_PER_BYTE = 10  # 8N1


@dataclass(frozen=True)
class ChannelParams:
    baud: int = 9600
    latency_s: float = 0.010  # Bluetooth SPP packetisation and radio delay, mean
    jitter_s: float = 0.003  # standard deviation of the delay, truncated at +-3 sigma
    loss: float = 0.0  # probability that a byte is lost
    corrupt: float = 0.0  # probability that a byte has one bit flipped

    def __post_init__(self):
        checks = [
            (300 <= self.baud <= 2_000_000, f"baud {self.baud} must be 300-2000000"),
            (0.0 <= self.latency_s <= 5.0, f"latency {self.latency_s} s must be 0-5 s"),
            (0.0 <= self.jitter_s <= 1.0, f"jitter {self.jitter_s} s must be 0-1 s"),
            (0.0 <= self.loss < 1.0, f"byte loss {self.loss} must be 0-1"),
            (0.0 <= self.corrupt < 1.0, f"byte corruption {self.corrupt} must be 0-1"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(message)

    @property
    def byte_time_s(self) -> float:
        return BITS_PER_BYTE / self.baud


class Channel:
    """Bytes written at a time leave the UART one byte time apart, after any bytes still queued,
    then cross the radio in one chunk with a jittered delay; chunks never overtake each other.
    `tx_backlog(now)` is what a 64-byte UART TX ring would still hold (the firmware checks it)."""

    def __init__(self, params: ChannelParams, rng: random.Random):
        self.params = params
        self._rng = rng
        self._uart_free_at = 0.0
        self._last_arrival = 0.0
        self._in_flight: deque[tuple[float, bytes]] = deque()
        self.bytes_sent = 0
        self.bytes_lost = 0
        self.bytes_corrupted = 0

    def tx_backlog(self, now: float) -> int:
        pending_s = self._uart_free_at - now
        return 0 if pending_s <= 0 else int(pending_s / self.params.byte_time_s + 0.999)

    def send(self, now: float, data: bytes) -> None:
        if not data:
            return
        p = self.params
        start = max(now, self._uart_free_at)
        self._uart_free_at = start + len(data) * p.byte_time_s
        self.bytes_sent += len(data)
        if p.loss or p.corrupt:
            data = self._damage(data)
        jitter = 0.0
        if p.jitter_s:
            jitter = max(-3.0, min(3.0, self._rng.gauss(0.0, 1.0))) * p.jitter_s
        arrival = max(self._uart_free_at + max(0.0, p.latency_s + jitter), self._last_arrival)
        self._last_arrival = arrival
        if data:
            self._in_flight.append((arrival, data))

    def _damage(self, data: bytes) -> bytes:
        out = bytearray()
        rng, p = self._rng, self.params
        for byte in data:
            if p.loss and rng.random() < p.loss:
                self.bytes_lost += 1
                continue
            if p.corrupt and rng.random() < p.corrupt:
                byte ^= 1 << rng.randrange(8)
                self.bytes_corrupted += 1
            out.append(byte)
        return bytes(out)

    def next_arrival(self) -> float | None:
        return self._in_flight[0][0] if self._in_flight else None

    def receive(self, now: float) -> bytes:
        """Everything that has arrived by `now`."""
        chunks = []
        while self._in_flight and self._in_flight[0][0] <= now:
            chunks.append(self._in_flight.popleft()[1])
        return b"".join(chunks)
