"""The control loop's clock under the cloud: wall-clock pacing of a lockstep emulator, and the loop's timing figures."""
from __future__ import annotations

import time


def _percentiles(values, scale: float = 1.0) -> dict:
    if not values:
        return {"median": None, "p99": None, "max": None}
    ordered = sorted(values)
    pick = lambda q: ordered[min(len(ordered) - 1, int(q * len(ordered)))]  # noqa: E731
    return {"median": round(pick(0.5) * scale, 3), "p99": round(pick(0.99) * scale, 3), "max": round(ordered[-1] * scale, 3)}


class LoopClock:
    """An on_sample hook: notes the wall time of every cycle and, when `pace`, holds a lockstep
    emulator's virtual clock to the wall clock (so the cloud's latency is felt as a robot feels it)."""

    def __init__(self, pace: bool):
        self.pace = pace
        self.wall: list[float] = []
        self.mcu: list[float] = []
        self._origin: float | None = None
        self.behind_s = 0.0   # how far the loop fell behind the wall clock at worst (paced runs)

    def __call__(self, row, command, m) -> None:
        now = time.perf_counter()
        if self._origin is None:
            self._origin = now - m.t_s
        if self.pace:
            ahead = self._origin + m.t_s - now
            if ahead > 0:
                time.sleep(ahead)
            else:
                self.behind_s = max(self.behind_s, -ahead)
        self.wall.append(now)
        self.mcu.append(m.t_s)

    def figures(self, record, period_s: float) -> dict:
        wall = [b - a for a, b in zip(self.wall, self.wall[1:])]
        mcu = [b - a for a, b in zip(self.mcu, self.mcu[1:])]
        return {
            "cycles": len(self.wall),
            "period_ms": _percentiles(wall, 1e3),          # wall time between cycles
            "sample_dt_ms": _percentiles(mcu, 1e3),        # the MCU's time between the samples used
            "skipped_samples": sum(max(0, round(d / period_s) - 1) for d in mcu),
            "controller_step_us": _percentiles(record.step_us),
            "planner_us": _percentiles(record.planner_us),
            "paced": self.pace, "behind_max_ms": round(self.behind_s * 1e3, 3),
        }
