"""The reference's clock: slowed to what the wheels can give, so a path is followed, not a clock raced.

When the wheels saturate (a weak motor, a sharp detour) a time-parameterised reference runs away
from the robot; the outer loop then aims at a point ahead on the path and the robot cuts the
path's curves. The reference time tau therefore advances at a rate <= 1, set by two governors:
 - feasibility (`outer.feasible_time_scaling`): the trajectory's own wheel speeds over the next
   `feasibility_lookahead_s`, through the Jacobian, against the top speed each wheel can reach
   (the controller's adapted estimate when it has one, else the nominal no-load speed) times
   `speed_headroom_fraction`; the rest is left to the feedback. It acts before the robot lags.
 - lag (`outer.time_scaling`): full speed while the robot's along-path lag is within
   lag_allowance_m, down linearly to min_time_rate as the lag grows by lag_span_m more.
The rate falls at once and recovers at `time_rate_recovery_per_s`; it never exceeds 1, so on a
robot that keeps up nothing changes. Seen by the controller, the reference's velocity is scaled
by the rate as well: position and feedforward stay consistent.
"""
from __future__ import annotations

import math

from host.control.base import RefPoint
from host.control.outer_loop import limit_factor, wheel_speeds_of


class ReferenceClock:
    def __init__(self, cfg, body_jacobian=None, nominal_limit_m_s: float | None = None):
        self.lag_on = cfg["outer.time_scaling"]
        self.feasible_on = cfg["outer.feasible_time_scaling"] and body_jacobian is not None
        self.enabled = self.lag_on or self.feasible_on
        self.allowance = cfg["outer.lag_allowance_m"]
        self.span = cfg["outer.lag_span_m"]
        self.min_rate = cfg["outer.min_time_rate"]
        self.headroom = cfg["outer.speed_headroom_fraction"]
        self.lookahead_s = cfg["outer.feasibility_lookahead_s"]
        self.recovery = cfg["outer.time_rate_recovery_per_s"]
        self._rows = [tuple(float(v) for v in row) for row in body_jacobian] if body_jacobian is not None else []
        self._nominal = ((nominal_limit_m_s, nominal_limit_m_s),) * 3 if nominal_limit_m_s else None
        self.tau = 0.0
        self.rate = 1.0
        self._t = None
        self._dt = 0.0

    def advance(self, t: float) -> float:
        """The reference time at the measurement time t (both in seconds from the run's start)."""
        if not self.enabled:
            self.tau = t
        elif self._t is not None:
            self._dt = t - self._t
            self.tau += self.rate * self._dt
        self._t = t
        return self.tau

    def observe(self, pose, base, limits=None) -> None:
        """Sets the rate for the next interval. `base` is the unscaled reference (a function of tau);
        `limits` the controller's (forward, reverse) top speed of each wheel in m/s, if it knows them."""
        if not self.enabled:
            return
        target = 1.0
        if self.lag_on:
            target = min(target, self._lag_rate(pose, base(self.tau)))
        if self.feasible_on:
            target = min(target, self._feasible_rate(pose[2], base, limits or self._nominal))
        target = max(self.min_rate, target)
        self.rate = target if target < self.rate else min(target, self.rate + self.recovery * self._dt)

    def _lag_rate(self, pose, ref: RefPoint) -> float:
        speed = math.hypot(ref.vx_m_s, ref.vy_m_s)
        lag = 0.0
        if speed > 1e-3:
            lag = ((ref.x_m - pose[0]) * ref.vx_m_s + (ref.y_m - pose[1]) * ref.vy_m_s) / speed
        excess = max(0.0, lag - self.allowance)
        return 1.0 - (1.0 - self.min_rate) * excess / self.span

    def _feasible_rate(self, heading: float, base, limits) -> float:
        if not limits:
            return 1.0
        usable = [(self.headroom * forward, self.headroom * reverse) for forward, reverse in limits]
        rate = 1.0
        for k in range(3):
            r = base(self.tau + self.lookahead_s * k / 2.0)
            rate = min(rate, limit_factor(wheel_speeds_of(self._rows, heading, r.vx_m_s, r.vy_m_s, r.wz_rad_s),
                                          usable))
        return rate

    def mapped(self, base, t: float):
        """The reference as the controller sees it: times near t map to times near tau, and its
        velocity is the path's velocity at the rate tau runs."""
        if not self.enabled:
            return base
        tau, rate = self.tau, self.rate

        def fn(x: float) -> RefPoint:
            r = base(tau + (x - t) * rate)
            return RefPoint(r.x_m, r.y_m, r.heading_rad, r.vx_m_s * rate, r.vy_m_s * rate, r.wz_rad_s * rate)

        return fn
