"""A polyline with arc length: where a point lies along it and beside it, and points at (s, n)."""
from __future__ import annotations

import bisect
import math


class PathIndex:
    def __init__(self, points):
        self.points = [(float(x), float(y)) for x, y in points]
        self.s = [0.0]
        for a, b in zip(self.points, self.points[1:]):
            self.s.append(self.s[-1] + math.dist(a, b))
        self._hint = 0

    @property
    def length_m(self) -> float:
        return self.s[-1]

    def locate(self, p, window: int | None = None):
        """(arc length of the nearest point, signed lateral offset, left positive)."""
        best = (float("inf"), 0.0, 0.0)
        n = len(self.points) - 1
        lo, hi = (0, n) if window is None else (max(0, self._hint - window), min(n, self._hint + window))
        for i in range(lo, hi):
            (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
            dx, dy = x1 - x0, y1 - y0
            seg2 = dx * dx + dy * dy
            f = 0.0 if seg2 == 0 else max(0.0, min(1.0, ((p[0] - x0) * dx + (p[1] - y0) * dy) / seg2))
            cx, cy = x0 + f * dx, y0 + f * dy
            d = math.hypot(p[0] - cx, p[1] - cy)
            if d < best[0]:
                seg = math.sqrt(seg2) or 1.0
                side = (dx * (p[1] - y0) - dy * (p[0] - x0)) / seg
                best = (d, self.s[i] + f * seg, math.copysign(d, side) if side else 0.0)
                if window is not None:
                    self._hint = i
        return best[1], best[2]

    def progress(self, p) -> float:
        """Arc length of the robot's position, searched near the last answer (cheap each cycle)."""
        return self.locate(p, window=40)[0]

    def point_at(self, s: float, n: float):
        """The point at arc length s, shifted n to the left of the path."""
        s = max(0.0, min(self.length_m, s))
        i = max(0, min(len(self.points) - 2, bisect.bisect_right(self.s, s) - 1))
        (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
        seg = (self.s[i + 1] - self.s[i]) or 1.0
        f = (s - self.s[i]) / seg
        ux, uy = (x1 - x0) / seg, (y1 - y0) / seg
        return (x0 + f * (x1 - x0) - n * uy, y0 + f * (y1 - y0) + n * ux)

    def samples_after(self, s0: float, step_m: float):
        out, s = [], s0
        while s < self.length_m:
            out.append(s)
            s += step_m
        out.append(self.length_m)
        return out
