"""A polyline with arc length: where a point lies along it and beside it, and points at (s, n) in its own frame.

The frame's normal turns smoothly from vertex to vertex (each vertex's is the mean of its two
segments'), so an offset path on a curve is a curve, not a polyline with steps at the vertices.
On a closed or self-crossing track the nearest point of the whole path may be on another
branch: the planner's searches take an arc-length window near the robot's progress.
"""
from __future__ import annotations

import bisect
import math

import numpy as np

LOCATED_KEPT = 256  # whole-path answers remembered (a few obstacles' centres as their echoes come in)
PROGRESS_BACK_M, PROGRESS_AHEAD_M = 0.5, 1.0  # the robot's progress is searched this far either side of the last
FRAME_SPAN_M = 0.15  # the frame's direction at s: the chord from s - this to s + this
CURVATURE_SPAN_M = 0.2  # the curvature that folds an offset at s: the sharpest within this either side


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
        self._frame = None  # (normals, curvature) at the vertices, made when first asked for
        self._interp = None  # the vertices' arc lengths, coordinates and normals as arrays (frame_at)
        self._sharpest: dict = {}
        self._located: dict = {}  # whole-path answers by point: the planner asks again for the same obstacle

    @property
    def _normals(self) -> np.ndarray:
        return self._vertex_frame()[0]

    @property
    def _curvature(self) -> np.ndarray:
        return self._vertex_frame()[1]

    def _vertex_frame(self):
        # A detour's index is searched, never offset from: its frame is not made. The planner
        # makes the track's before the run (fold_limit).
        if self._frame is None:
            self._frame = _vertex_frame(np.array(self.s), np.array(self.points, dtype=float).reshape(-1, 2))
        return self._frame

    @property
    def sharpest_curvature_per_m(self) -> float:
        """The largest curvature anywhere along the path (0 for a straight one)."""
        return float(np.max(np.abs(self._curvature), initial=0.0))

    @property
    def length_m(self) -> float:
        return self.s[-1]

    def segments_between(self, s_lo: float, s_hi: float) -> tuple[int, int]:
        """The segments [lo, hi) that cover arc lengths s_lo..s_hi (at least one)."""
        n = len(self.points) - 1
        lo = max(0, bisect.bisect_right(self.s, s_lo) - 1)
        hi = min(n, bisect.bisect_left(self.s, s_hi))
        return (lo, hi) if hi > lo else (max(0, min(lo, n - 1)), max(1, min(lo + 1, n)))

    def locate(self, p, window: int | None = None, between: tuple[float, float] | None = None):
        """(arc length of the nearest point, signed lateral offset, left positive).

        window: only the segments within this many of the last windowed answer; between: only
        those within these arc lengths (s_lo, s_hi). Vectorised over the segments (numpy): the
        planner asks this for every echo, on paths of a few hundred points.
        """
        n = len(self.points) - 1
        if n < 1:
            return 0.0, 0.0
        if between is not None:
            lo, hi = self.segments_between(*between)
        else:
            lo, hi = (0, n) if window is None else (max(0, self._hint - window), min(n, self._hint + window))
        if hi <= lo:
            lo, hi = max(0, min(lo, n - 1)), max(1, min(hi + 1, n))
        px, py = float(p[0]), float(p[1])
        key = (px, py, lo, hi)
        if window is None:
            known = self._located.get(key)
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
            self._located[key] = answer
        return answer

    def distances(self, points, between: tuple[float, float] | None = None) -> np.ndarray:
        """Each point's distance from the path (or its stretch between arc lengths), the size of
        locate's offset, for many at once."""
        lo, hi = (0, len(self._x0)) if between is None else self.segments_between(*between)
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        x0, y0, dx, dy = self._x0[lo:hi], self._y0[lo:hi], self._dx[lo:hi], self._dy[lo:hi]
        wx, wy = xy[:, :1] - x0, xy[:, 1:] - y0
        f = (wx * dx + wy * dy) / self._safe_seg2[lo:hi]
        np.minimum(np.maximum(f, 0.0, out=f), 1.0, out=f)
        return np.hypot(wx - f * dx, wy - f * dy).min(axis=1)

    def progress(self, p) -> float:
        """Arc length of the robot's position, searched within an arc-length window of the last
        answer: where a closed or self-crossing track passes near itself, the robot's place stays
        on the branch it is on (cheap each cycle; asked several times a cycle for the same pose,
        answered once)."""
        key = (float(p[0]), float(p[1]))
        if key != self._progress_of:
            last = self._progress
            self._progress_of = key
            s = self.locate(key, between=(last - PROGRESS_BACK_M, last + PROGRESS_AHEAD_M))[0]
            if s >= min(self.length_m, last + PROGRESS_AHEAD_M) - 1e-9 and s < self.length_m:
                # At the window's far edge: the robot moved on further than a cycle's travel
                # since it was last asked (a new reference, a test placing it): look on ahead.
                s = self.locate(key, between=(last, self.length_m))[0]
            self._progress = s
        return self._progress

    def point_at(self, s: float, n: float):
        """The point at arc length s, shifted n to the left of the path."""
        s = max(0.0, min(self.length_m, s))
        i = max(0, min(len(self.points) - 2, bisect.bisect_right(self.s, s) - 1))
        (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
        seg = (self.s[i + 1] - self.s[i]) or 1.0
        f = (s - self.s[i]) / seg
        (ax, ay), (bx, by) = self._normals[i], self._normals[i + 1]
        nx, ny = ax + f * (bx - ax), ay + f * (by - ay)
        norm = math.hypot(nx, ny) or 1.0
        return (x0 + f * (x1 - x0) + n * nx / norm, y0 + f * (y1 - y0) + n * ny / norm)

    def points_at(self, s, n) -> list[tuple[float, float]]:
        """point_at for arrays of s and n at once."""
        s = np.minimum(np.maximum(np.asarray(s, dtype=float), 0.0), self.length_m)
        n = np.asarray(n, dtype=float)
        i = np.minimum(np.maximum(np.searchsorted(self._s0, s, side="right") - 1, 0), len(self._s0) - 1)
        x, y, nx, ny = self.frame_at(s)
        x, y = x + n * nx, y + n * ny
        return list(zip(x.tolist(), y.tolist()))

    def frame_at(self, s):
        """(x, y, normal x, normal y) at arc lengths s (an array): the track's own frame (linear
        along each segment, its normal blended between the vertices'; np.interp: the detour's
        shape asks this several times within a control cycle)."""
        s = np.asarray(s, dtype=float)
        if self._interp is None:
            normals = self._normals
            self._interp = (np.asarray(self.s), np.array([p[0] for p in self.points]),
                            np.array([p[1] for p in self.points]), normals[:, 0].copy(), normals[:, 1].copy())
        s_v, x_v, y_v, nx_v, ny_v = self._interp
        nx, ny = np.interp(s, s_v, nx_v), np.interp(s, s_v, ny_v)
        norm = np.hypot(nx, ny)
        norm = np.where(norm > 0, norm, 1.0)
        return np.interp(s, s_v, x_v), np.interp(s, s_v, y_v), nx / norm, ny / norm

    def fold_limit(self, s, side: int, fraction: float):
        """The largest offset towards `side` (+1 left) at arc lengths s before the offset path
        folds over itself: `fraction` of the radius of the sharpest curve within
        CURVATURE_SPAN_M, where the track turns towards that side (infinite where it turns away)."""
        k = np.interp(np.asarray(s, dtype=float), self.s, self._sharpest_towards(side))
        return np.where(k > 1e-6, fraction / np.maximum(k, 1e-6), np.inf)

    def _sharpest_towards(self, side: int) -> np.ndarray:
        """The sharpest curvature towards `side` within CURVATURE_SPAN_M of each vertex (made once)."""
        if side not in self._sharpest:
            s, k = np.asarray(self.s), self._curvature * side
            lo = np.searchsorted(s, s - CURVATURE_SPAN_M, side="left")
            hi = np.searchsorted(s, s + CURVATURE_SPAN_M, side="right")
            self._sharpest[side] = np.array([k[a:b].max() for a, b in zip(lo, hi)])
        return self._sharpest[side]

    def samples_after(self, s0: float, step_m: float):
        out, s = [], s0
        while s < self.length_m:
            out.append(s)
            s += step_m
        out.append(self.length_m)
        return out


def _vertex_frame(s: np.ndarray, xy: np.ndarray):
    """Each vertex's unit normal and the track's signed curvature there (left positive), from the
    chord over FRAME_SPAN_M either side: a drawn track's small kinks would swing a vertex's own
    normal, and an offset path half a metre out with it (it turns the frame, not the track)."""
    if len(xy) < 2 or s[-1] <= 0:
        return np.array([[0.0, 1.0]] * len(xy)), np.zeros(len(xy))
    ahead = np.column_stack([np.interp(s + FRAME_SPAN_M, s, xy[:, 0]), np.interp(s + FRAME_SPAN_M, s, xy[:, 1])])
    behind = np.column_stack([np.interp(s - FRAME_SPAN_M, s, xy[:, 0]), np.interp(s - FRAME_SPAN_M, s, xy[:, 1])])
    chord = ahead - behind
    norm = np.hypot(chord[:, 0], chord[:, 1])
    t = chord / np.where(norm > 1e-12, norm, 1.0)[:, None]
    normals = np.column_stack([-t[:, 1], t[:, 0]])
    angle = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    curvature = np.gradient(angle, s) if len(s) > 2 and np.all(np.diff(s) > 0) else np.zeros(len(s))
    return normals, curvature
