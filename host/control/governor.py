"""The reference's clock slows while the robot lags behind it: a path is followed, not a clock raced.

When the wheels saturate (a weak motor, a sharp detour) a time-parameterised reference runs away
from the robot; the outer loop then aims at a point ahead on the path and the robot cuts the
path's curves. The reference time tau advances at a rate of 1 while the robot's along-path lag
is within lag_allowance_m and slows linearly to min_rate as the lag grows by lag_span_m more.
It never runs faster than the clock, so on a robot that keeps up nothing changes.
"""
from __future__ import annotations

import math


class ReferenceClock:
    def __init__(self, cfg):
        self.enabled = cfg["outer.time_scaling"]
        self.allowance = cfg["outer.lag_allowance_m"]
        self.span = cfg["outer.lag_span_m"]
        self.min_rate = cfg["outer.min_time_rate"]
        self.tau = 0.0
        self.rate = 1.0
        self._t = None

    def advance(self, t: float) -> float:
        """The reference time at the measurement time t (both in seconds from the run's start)."""
        if not self.enabled:
            self.tau = t
        elif self._t is not None:
            self.tau += self.rate * (t - self._t)
        self._t = t
        return self.tau

    def observe(self, pose, ref) -> None:
        """Sets the rate for the next interval from how far the robot lags the reference point."""
        if not self.enabled:
            return
        speed = math.hypot(ref.vx_m_s, ref.vy_m_s)
        lag = 0.0
        if speed > 1e-3:
            lag = ((ref.x_m - pose[0]) * ref.vx_m_s + (ref.y_m - pose[1]) * ref.vy_m_s) / speed
        excess = max(0.0, lag - self.allowance)
        self.rate = max(self.min_rate, 1.0 - (1.0 - self.min_rate) * excess / self.span)

    def mapped(self, base, t: float):
        """The reference as the controller sees it: times near t map to times near tau."""
        if not self.enabled:
            return base
        tau, rate = self.tau, self.rate
        return lambda x: base(tau + (x - t) * rate)
