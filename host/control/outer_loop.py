"""The outer kinematic loop: world-frame pose error plus trajectory feedforward -> body twist -> wheel speeds."""
from __future__ import annotations

import math

from host.control.base import RefPoint, wrap_angle


def wheel_speeds_of(rows, heading_rad: float, vx_m_s: float, vy_m_s: float, wz_rad_s: float) -> list[float]:
    """A world-frame twist's three wheel speeds through the body Jacobian's rows (plain floats:
    this runs every cycle, where numpy's per-call cost dominates a 3x3 product)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    bx, by = c * vx_m_s + s * vy_m_s, -s * vx_m_s + c * vy_m_s
    return [r[0] * bx + r[1] * by + r[2] * wz_rad_s for r in rows]


def limit_factor(speeds, limits) -> float:
    """The one factor <= 1 that brings every wheel within its (forward, reverse) limit in the
    direction it turns."""
    factor = 1.0
    for v, (forward, reverse) in zip(speeds, limits):
        top = forward if v >= 0.0 else reverse
        if abs(v) > top:
            factor = min(factor, top / abs(v))
    return factor


class OuterLoop:
    """PI on the world-frame pose error, with the reference velocity fed forward; the wheel speeds
    come through the Jacobian and are scaled together when one would exceed its limit (`v_limit_m_s`,
    or the caller's per-wheel limits). The integral stops while the wheels are saturated
    (anti-windup) and is clamped."""

    def __init__(self, cfg, kinematics, v_limit_m_s: float):
        self.kp, self.ki = cfg["outer.kp_xy"], cfg["outer.ki_xy"]
        self.kp_h, self.ki_h = cfg["outer.kp_heading"], cfg["outer.ki_heading"]
        self.lim_xy, self.lim_h = cfg["outer.integral_limit_m"], cfg["outer.integral_limit_rad"]
        self.kin = kinematics
        self.v_limit = v_limit_m_s
        rows = kinematics.body_jacobian
        self._rows = tuple(tuple(float(v) for v in row) for row in rows)
        self.ix = self.iy = self.ih = 0.0
        self.error = (0.0, 0.0, 0.0)
        self.accel_limit = cfg["outer.wheel_accel_limit_m_s2"]
        self.previous = [0.0, 0.0, 0.0]

    def reset(self) -> None:
        self.ix = self.iy = self.ih = 0.0
        self.previous = [0.0, 0.0, 0.0]

    def wheel_speeds(self, pose, ref: RefPoint, dt: float, saturated: bool, feedforward: RefPoint | None = None,
                     limits=None):
        """Returns (three wheel speeds m/s, scale factor <= 1). `feedforward` (default `ref`) supplies
        the velocity fed forward: a caller whose wheels lag by a known time constant takes it that
        much ahead on the trajectory. `limits`: each wheel's (forward, reverse) speed limit, m/s,
        in place of `v_limit` for all (a caller that knows its wheels' top speeds)."""
        ff = feedforward or ref
        ex, ey = ref.x_m - pose[0], ref.y_m - pose[1]
        eh = wrap_angle(ref.heading_rad - pose[2])
        self.error = (ex, ey, eh)
        if not saturated:
            self.ix = max(-self.lim_xy, min(self.lim_xy, self.ix + ex * dt))
            self.iy = max(-self.lim_xy, min(self.lim_xy, self.iy + ey * dt))
            self.ih = max(-self.lim_h, min(self.lim_h, self.ih + eh * dt))
        vx = ff.vx_m_s + self.kp * ex + self.ki * self.ix
        vy = ff.vy_m_s + self.kp * ey + self.ki * self.iy
        wz = ff.wz_rad_s + self.kp_h * eh + self.ki_h * self.ih
        speeds = wheel_speeds_of(self._rows, pose[2], vx, vy, wz)
        factor = limit_factor(speeds, limits or ((self.v_limit, self.v_limit),) * 3)
        speeds = [v * factor for v in speeds]
        # Traction: a wheel asked to change speed faster than the floor can follow slips, and slip
        # is what odometry cannot see. The change of all three is scaled by one factor, so the
        # direction of the change is kept.
        step = max(abs(v - p) for v, p in zip(speeds, self.previous))
        allowed = self.accel_limit * dt
        if dt > 0 and step > allowed:
            k = allowed / step
            speeds = [p + k * (v - p) for v, p in zip(speeds, self.previous)]
        self.previous = speeds
        return speeds, factor
