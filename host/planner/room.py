"""The room a detour has beside the track: the walls of a known map, along the track's normal, and echoes near them."""
from __future__ import annotations

import math

import numpy as np

WALL_ECHO_M = 0.10  # an echo this near a known wall is the wall's (the map's and the pose's errors)
CONE_RAYS = 9  # rays across a sensor's cone where its nearest wall is looked for
CROSSING_STEP_M = 0.02  # the track is sampled this finely for where its corridor meets a wall


class Walls:
    """The wall segments of a known room (x1, y1, x2, y2 in metres), for the planner's questions."""

    def __init__(self, segments):
        seg = np.asarray(list(segments), dtype=float).reshape(-1, 4)
        self._a, self._e = seg[:, :2], seg[:, 2:] - seg[:, :2]
        self._e2 = np.where((self._e ** 2).sum(axis=1) > 0, (self._e ** 2).sum(axis=1), np.inf)

    @property
    def empty(self) -> bool:
        return len(self._a) == 0

    def along(self, x, y, dx, dy) -> np.ndarray:
        """For rays from (x, y) along unit (dx, dy) (arrays), the distance to the first wall (inf: none)."""
        x, y, dx, dy = (np.asarray(v, dtype=float)[:, None] for v in (x, y, dx, dy))
        ex, ey = self._e[:, 0], self._e[:, 1]
        wx, wy = self._a[:, 0] - x, self._a[:, 1] - y
        denom = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / denom   # along the ray
            u = (wx * dy - wy * dx) / denom   # along the wall
        hit = (np.abs(denom) > 1e-12) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        return np.where(hit, t, np.inf).min(axis=1) if len(self._a) else np.full(len(x), np.inf)

    def distances(self, points) -> np.ndarray:
        """For each point (an N x 2 array), its distance to the nearest wall (inf: no walls)."""
        p = np.asarray(points, dtype=float).reshape(-1, 1, 2)
        if self.empty:
            return np.full(len(p), np.inf)
        w = p - self._a[None, :, :]
        f = np.clip((w * self._e[None, :, :]).sum(axis=2) / self._e2[None, :], 0.0, 1.0)
        d = np.hypot(w[..., 0] - f * self._e[None, :, 0], w[..., 1] - f * self._e[None, :, 1])
        return d.min(axis=1)

    def crossings(self, track, clearance_m: float) -> list[tuple[float, tuple[float, float]]]:
        """Where the robot on the track (a PathIndex) would first come within `clearance_m` of a
        wall, each time it does: (arc length, the track's point there). A detour keeps within the
        walls and so cannot go round one: the robot has to stop short of these."""
        s = np.arange(0.0, track.length_m + CROSSING_STEP_M, CROSSING_STEP_M)
        points = np.array(track.points_at(s, np.zeros_like(s)))
        inside = self.distances(points) < clearance_m
        first = np.flatnonzero(inside & ~np.r_[False, inside[:-1]])
        return [(float(s[i]), (float(points[i, 0]), float(points[i, 1]))) for i in first]

    def room_along(self, track, s, side: int, clear_m: float) -> np.ndarray:
        """At arc lengths s of the track (a PathIndex), how far towards `side` (+1 left) along its
        normal the robot's centre may go and keep clear_m from the first wall; never below the
        track itself (where the track runs near a wall, the planner stops short of it)."""
        px, py, nx, ny = track.frame_at(s)
        return np.maximum(self.along(px, py, side * nx, side * ny) - clear_m, 0.0)

    def closest_pass(self, track, s, n, within_m: float) -> float | None:
        """The least distance to a wall of the points at arc lengths s and offsets n (towards the
        left) of the track, where it is under within_m and nearer than the track's own point there;
        None if nowhere."""
        x, y, nx, ny = track.frame_at(np.minimum(np.maximum(s, 0.0), track.length_m))
        gaps = self.distances(np.stack((x + n * nx, y + n * ny), axis=1))
        close = gaps < within_m
        if not close.any():
            return None  # the common case, within the control cycle's budget
        close[close] = gaps[close] < self.distances(np.stack((x[close], y[close]), axis=1)) - 1e-3
        return float(np.min(gaps[close])) if close.any() else None

    def near(self, point, within_m: float = WALL_ECHO_M) -> bool:
        """Whether a point lies within `within_m` of a wall."""
        if self.empty:
            return False
        w = np.asarray(point, dtype=float) - self._a
        f = np.clip((w * self._e).sum(axis=1) / self._e2, 0.0, 1.0)
        d = np.hypot(w[:, 0] - f * self._e[:, 0], w[:, 1] - f * self._e[:, 1])
        return bool(d.min() <= within_m)

    def echoed(self, origin, angle_rad: float, distance_m: float, half_cone_rad: float,
               within_m: float = WALL_ECHO_M) -> bool:
        """Whether a reading from a sensor at `origin` looking along `angle_rad` is a known wall's:
        the nearest wall across its cone lies at that distance. A sonar answers with the nearest
        surface anywhere in its cone: a wall met obliquely echoes from the cone's edge, and placed
        on the axis the echo lies short of the wall, by up to 0.3 m at 3 m (room/nominal seeds
        31, 34 and 35 took such echoes for an obstacle 1.5 m beside the track and stopped)."""
        if self.empty:
            return False
        rays = np.linspace(angle_rad - half_cone_rad, angle_rad + half_cone_rad, CONE_RAYS)
        n = len(rays)
        nearest = float(np.min(self.along(np.full(n, origin[0]), np.full(n, origin[1]), np.cos(rays), np.sin(rays))))
        return math.isfinite(nearest) and abs(distance_m - nearest) <= within_m
