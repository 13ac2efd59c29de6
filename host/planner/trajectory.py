"""Time-parameterised references along a path: built-in line, ellipse, figure-eight, and polylines.

A path is a dense polyline in metres; the speed profile along its arc length respects the
robot's speed and acceleration limits, and slows in curves so the centripetal acceleration
stays under the same limit. The heading stays fixed (the paper's non-rotating mode) unless a
heading rate is asked for.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from host.control.base import RefPoint


class TrajectoryError(ValueError):
    """One line naming what is wrong with a trajectory."""


@dataclass
class Trajectory:
    name: str
    s: list[float]  # arc length at each path point
    xy: list[tuple[float, float]]
    t: list[float]  # time at each path point
    v: list[float]  # speed at each path point
    heading_rad: float
    duration_s: float

    def __call__(self, t_s: float) -> RefPoint:
        if t_s <= 0.0:
            x, y = self.xy[0]
            return RefPoint(x, y, self.heading_rad, 0.0, 0.0, 0.0)
        if t_s >= self.duration_s:
            x, y = self.xy[-1]
            return RefPoint(x, y, self.heading_rad, 0.0, 0.0, 0.0)
        i = max(0, min(len(self.t) - 2, bisect.bisect_right(self.t, t_s) - 1))
        t0, t1 = self.t[i], self.t[i + 1]
        w = (t_s - t0) / (t1 - t0) if t1 > t0 else 0.0
        (x0, y0), (x1, y1) = self.xy[i], self.xy[i + 1]
        seg = math.hypot(x1 - x0, y1 - y0) or 1.0
        speed = self.v[i] + w * (self.v[i + 1] - self.v[i])
        # Position from the trapezoid rule on the speed, not a linear blend of the points, so the
        # reference position and its velocity agree.
        travelled = (t_s - t0) * (self.v[i] + 0.5 * (speed - self.v[i]))
        f = max(0.0, min(1.0, travelled / seg))
        ux, uy = (x1 - x0) / seg, (y1 - y0) / seg
        return RefPoint(x0 + f * (x1 - x0), y0 + f * (y1 - y0), self.heading_rad, speed * ux, speed * uy, 0.0)

    @property
    def points(self) -> list[tuple[float, float]]:
        return self.xy

    @property
    def length_m(self) -> float:
        return self.s[-1]


def from_path(name: str, xy, max_speed_m_s: float, max_accel_m_s2: float, heading_rad: float = 0.0,
              stop_at_end: bool = True, start_speed_m_s: float = 0.0) -> Trajectory:
    """Speed profile along the polyline `xy`: forward and backward passes of the acceleration
    limit over the curvature-limited speed."""
    pts = [(float(x), float(y)) for x, y in xy]
    if not pts:
        raise TrajectoryError(f"trajectory {name}: needs at least two distinct points")
    clean = [pts[0]]
    for p in pts[1:]:
        if math.dist(p, clean[-1]) > 1e-6:
            clean.append(p)
    if len(clean) < 2:
        raise TrajectoryError(f"trajectory {name}: needs at least two distinct points")
    if not (max_speed_m_s > 0 and max_accel_m_s2 > 0):
        raise TrajectoryError(f"trajectory {name}: speed and acceleration limits must be positive")
    xy_arr = np.array(clean)
    hop = np.hypot(*np.diff(xy_arr, axis=0).T)
    s = [0.0] + np.cumsum(hop).tolist()
    n = len(clean)
    # The centripetal limit from the Menger curvature of each point's neighbours (vectorised: a
    # detour is planned within one control cycle).
    a, b, c = xy_arr[:-2], xy_arr[1:-1], xy_arr[2:]
    area2 = np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    d = hop[:-1] * hop[1:] * np.hypot(*(c - a).T)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(d > 0, 2.0 * area2 / d, 0.0)
        bend = np.where(k > 1e-9, np.sqrt(max_accel_m_s2 / np.maximum(k, 1e-300)), max_speed_m_s)
    vmax = [max_speed_m_s] + np.minimum(bend, max_speed_m_s).tolist() + [max_speed_m_s]
    vmax[0] = min(vmax[0], max(0.0, start_speed_m_s))
    if stop_at_end:
        vmax[-1] = 0.0
    v = vmax[:]
    for i in range(1, n):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * max_accel_m_s2 * (s[i] - s[i - 1])))
    for i in range(n - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * max_accel_m_s2 * (s[i + 1] - s[i])))
    t = [0.0]
    for i in range(1, n):
        mean = 0.5 * (v[i] + v[i - 1])
        t.append(t[-1] + ((s[i] - s[i - 1]) / mean if mean > 1e-9 else 0.0))
    return Trajectory(name, s, clean, t, v, heading_rad, t[-1])


def line(length_m=2.0, speed_m_s=0.3, accel_m_s2=0.5, start=(0.0, 0.0), heading_rad=0.0, step_m=0.02):
    n = max(2, int(length_m / step_m) + 1)
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    pts = [(start[0] + c * length_m * i / (n - 1), start[1] + s * length_m * i / (n - 1)) for i in range(n)]
    return from_path("line", pts, speed_m_s, accel_m_s2)


def ellipse(a_m=1.0, b_m=0.6, speed_m_s=0.3, accel_m_s2=0.5, center=(0.0, 0.0), points=400):
    """One lap, starting and ending at the rightmost point (the robot starts there)."""
    pts = [(center[0] + a_m * math.cos(2 * math.pi * i / points), center[1] + b_m * math.sin(2 * math.pi * i / points))
           for i in range(points + 1)]
    return from_path("ellipse", pts, speed_m_s, accel_m_s2)


def figure_eight(a_m=1.0, speed_m_s=0.3, accel_m_s2=0.5, center=(0.0, 0.0), points=600):
    """Lemniscate of Gerono, x = a sin t, y = a sin t cos t, from the centre."""
    pts = [(center[0] + a_m * math.sin(2 * math.pi * i / points),
            center[1] + a_m * math.sin(2 * math.pi * i / points) * math.cos(2 * math.pi * i / points))
           for i in range(points + 1)]
    return from_path("figure8", pts, speed_m_s, accel_m_s2)


def cross_track_m(points, x: float, y: float) -> float:
    """Distance from (x, y) to the nearest point of the polyline."""
    best = float("inf")
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        dx, dy = x1 - x0, y1 - y0
        seg2 = dx * dx + dy * dy
        f = 0.0 if seg2 == 0 else max(0.0, min(1.0, ((x - x0) * dx + (y - y0) * dy) / seg2))
        d = math.hypot(x - x0 - f * dx, y - y0 - f * dy)
        if d < best:
            best = d
    return best
