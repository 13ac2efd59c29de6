"""A polyline with arc length: where a point lies along it and beside it, and points at (s, n)."""
from __future__ import annotations

import bisect
import math

import numpy as np

LOCATED_KEPT = 256  # whole-path answers remembered (a few obstacles' centres as their echoes come in)


class PathIndex:
    def __init__(self, points):
        self.points = [(float(x), float(y)) for x, y in points]
        self.s = [0.0]
        for a, b in zip(self.points, self.points[1:]):
            self.s.append(self.s[-1] + math.dist(a, b))
        xy = np.array(self.points, dtype=float).reshape(-1, 2)
        self._start, self._delta = xy[:-1], np.diff(xy, axis=0)
        self._seg2 = np.einsum("ij,ij->i", self._delta, self._delta)
        self._seg = np.sqrt(self._seg2)
        self._s0 = np.array(self.s[:-1])
        # A segment's length as the arc length sees it: one shorter than the arc length's
        # resolution has none (point_at divides by the same).
        self._span = np.diff(np.array(self.s))
        # For locate, per coordinate; a zero-length segment's squared length counts as infinite,
        # so the projection onto it is 0: its nearest point is its start.
        self._x0, self._y0 = self._start[:, 0], self._start[:, 1]
        self._dx, self._dy = self._delta[:, 0], self._delta[:, 1]
        self._safe_seg2 = np.where(self._seg2 > 0, self._seg2, np.inf)
        self._hint = 0
        self._progress_of, self._progress = None, 0.0
        self._located: dict = {}  # whole-path answers by point: the planner asks again for the same obstacle

    @property
    def length_m(self) -> float:
        return self.s[-1]

    def locate(self, p, window: int | None = None):
        """(arc length of the nearest point, signed lateral offset, left positive).

        Vectorised over the segments (numpy): the planner asks this for every echo, on paths of
        a few hundred points.
        """
        n = len(self.points) - 1
        if n < 1:
            return 0.0, 0.0
        lo, hi = (0, n) if window is None else (max(0, self._hint - window), min(n, self._hint + window))
        if hi <= lo:
            lo, hi = max(0, min(lo, n - 1)), max(1, min(hi + 1, n))
        px, py = float(p[0]), float(p[1])
        if window is None:
            known = self._located.get((px, py))
            if known is not None:
                return known
        dx, dy = self._dx[lo:hi], self._dy[lo:hi]
        wx, wy = px - self._x0[lo:hi], py - self._y0[lo:hi]
        f = (wx * dx + wy * dy) / self._safe_seg2[lo:hi]
        np.minimum(np.maximum(f, 0.0, out=f), 1.0, out=f)  # np.clip's wrapper costs more than the work
        gx, gy = wx - f * dx, wy - f * dy
        k = int(np.argmin(np.hypot(gx, gy)))
        i = lo + k
        if window is not None:
            self._hint = i
        fk, gxk, gyk = float(f[k]), float(gx[k]), float(gy[k])
        seg = float(self._seg[i]) or 1.0
        side = (float(dx[k]) * float(wy[k]) - float(dy[k]) * float(wx[k])) / seg
        d = math.hypot(gxk, gyk)
        answer = float(self._s0[i]) + fk * seg, (math.copysign(d, side) if side else 0.0)
        if window is None:
            if len(self._located) >= LOCATED_KEPT:
                self._located.clear()
            self._located[(px, py)] = answer
        return answer

    def distances(self, points) -> np.ndarray:
        """Each point's distance from the path, the size of locate's offset, for many at once."""
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        wx, wy = xy[:, :1] - self._x0, xy[:, 1:] - self._y0
        f = (wx * self._dx + wy * self._dy) / self._safe_seg2
        np.minimum(np.maximum(f, 0.0, out=f), 1.0, out=f)
        return np.hypot(wx - f * self._dx, wy - f * self._dy).min(axis=1)

    def progress(self, p) -> float:
        """Arc length of the robot's position, searched near the last answer (cheap each cycle;
        asked several times a cycle for the same pose, answered once)."""
        key = (float(p[0]), float(p[1]))
        if key != self._progress_of:
            self._progress_of, self._progress = key, self.locate(key, window=40)[0]
        return self._progress

    def point_at(self, s: float, n: float):
        """The point at arc length s, shifted n to the left of the path."""
        s = max(0.0, min(self.length_m, s))
        i = max(0, min(len(self.points) - 2, bisect.bisect_right(self.s, s) - 1))
        (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
        seg = (self.s[i + 1] - self.s[i]) or 1.0
        f = (s - self.s[i]) / seg
        ux, uy = (x1 - x0) / seg, (y1 - y0) / seg
        return (x0 + f * (x1 - x0) - n * uy, y0 + f * (y1 - y0) + n * ux)

    def points_at(self, s, n) -> list[tuple[float, float]]:
        """point_at for arrays of s and n at once."""
        s = np.minimum(np.maximum(np.asarray(s, dtype=float), 0.0), self.length_m)
        n = np.asarray(n, dtype=float)
        i = np.minimum(np.maximum(np.searchsorted(self._s0, s, side="right") - 1, 0), len(self._s0) - 1)
        seg = np.where(self._span[i] > 0, self._span[i], 1.0)
        f = (s - self._s0[i]) / seg
        u = self._delta[i] / seg[:, None]
        x = self._start[i, 0] + f * self._delta[i, 0] - n * u[:, 1]
        y = self._start[i, 1] + f * self._delta[i, 1] + n * u[:, 0]
        return list(zip(x.tolist(), y.tolist()))

    def samples_after(self, s0: float, step_m: float):
        out, s = [], s0
        while s < self.length_m:
            out.append(s)
            s += step_m
        out.append(self.length_m)
        return out
