"""The link delay the predictor compensates, and the commands already on their way to the motors."""
from __future__ import annotations

import bisect
from collections import deque


class DelayEstimate:
    """Sample-to-actuation delay: the median command acknowledgement latency (command down, wait
    for the next telemetry tick, STATE up) minus half a telemetry period, the tick's mean wait.
    Until enough acknowledgements are in it is the configured initial value."""

    def __init__(self, initial_s: float, max_s: float, period_s: float = 0.015, min_samples: int = 8):
        self.initial_s, self.max_s, self.period_s, self.min_samples = initial_s, max_s, period_s, min_samples

    def value(self, latencies_s) -> float:
        if latencies_s is None or len(latencies_s) < self.min_samples:
            return self.initial_s
        recent = sorted(list(latencies_s)[-64:])
        median = recent[len(recent) // 2]
        return max(0.0, min(self.max_s, median - self.period_s / 2))


class InputHistory:
    """Commands with the MCU time at which each takes effect (the sample instant it was computed
    from plus the delay): what the motors have been, and will be, given."""

    def __init__(self, size: int = 256):
        self._times: deque[float] = deque(maxlen=size)
        self._values: deque[tuple[float, ...]] = deque(maxlen=size)
        self.initial: tuple[float, ...] = (0.0, 0.0, 0.0)

    def add(self, effective_at_s: float, values: tuple[float, ...]) -> None:
        while self._times and self._times[-1] >= effective_at_s:  # a shorter delay overtakes
            self._times.pop()
            self._values.pop()
        self._times.append(effective_at_s)
        self._values.append(values)

    def at(self, t_s: float) -> tuple[float, ...]:
        i = bisect.bisect_right(self._times, t_s) - 1
        return self._values[i] if i >= 0 else self.initial

    def segments(self, t0_s: float, t1_s: float):
        """(start, end, values) pieces of constant input covering [t0, t1]."""
        out = []
        t = t0_s
        values = self.at(t0_s)
        i = bisect.bisect_right(self._times, t0_s)
        while i < len(self._times) and self._times[i] < t1_s:
            out.append((t, self._times[i], values))
            t, values = self._times[i], self._values[i]
            i += 1
        out.append((t, t1_s, values))
        return out
