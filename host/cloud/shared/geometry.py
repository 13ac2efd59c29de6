"""A world's obstacles as numpy arrays: vectorised clearance and exact swept-disc tests for roadmap edges."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from host.world.types import World

# Edges are tested in blocks so that the (edges x obstacles) temporaries stay a few MB.
_BLOCK = 2048


def _point_segment_distance(px, py, x1, y1, x2, y2):
    """Broadcast distance from points (px, py) to segments (x1, y1)-(x2, y2)."""
    ex, ey = x2 - x1, y2 - y1
    wx, wy = px - x1, py - y1
    length2 = ex * ex + ey * ey
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(length2 > 0.0, (wx * ex + wy * ey) / length2, 0.0)
    u = np.clip(u, 0.0, 1.0)
    return np.hypot(wx - u * ex, wy - u * ey)


def segment_segment_distance(a, b, c, d):
    """Broadcast distance between segments ab and cd (arrays of shape (..., 2)); 0 where they cross."""
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    cx, cy, dx, dy = c[..., 0], c[..., 1], d[..., 0], d[..., 1]
    dist = np.minimum(
        np.minimum(_point_segment_distance(ax, ay, cx, cy, dx, dy), _point_segment_distance(bx, by, cx, cy, dx, dy)),
        np.minimum(_point_segment_distance(cx, cy, ax, ay, bx, by), _point_segment_distance(dx, dy, ax, ay, bx, by)))
    o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    crossing = (o1 * o2 < 0.0) & (o3 * o4 < 0.0)
    return np.where(crossing, 0.0, dist)


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd test of (n, 2) points against one (k, 2) polygon."""
    px, py = points[:, 0:1], points[:, 1:2]
    x1, y1 = polygon[:, 0], polygon[:, 1]
    x2, y2 = np.roll(x1, 1), np.roll(y1, 1)
    straddles = (y1 > py) != (y2 > py)
    with np.errstate(invalid="ignore", divide="ignore"):
        x_cross = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
    return (np.count_nonzero(straddles & (px < x_cross), axis=1) % 2) == 1


@dataclass(frozen=True)
class ObstacleSet:
    """Circles (x, y, r), segments (x1, y1, x2, y2: polygon edges, walls, walls at the bounds), polygons."""

    circles: np.ndarray
    segments: np.ndarray
    polygons: tuple[np.ndarray, ...]
    box: tuple[float, float, float, float] | None  # the bounds, (x_min, x_max, y_min, y_max)
    walls_at_bounds: bool = False
    # All polygon edges stacked (x1, y1, x2, y2), polygon by polygon, and where each polygon's run starts.
    _poly_edges: np.ndarray = field(init=False, repr=False, compare=False)
    _poly_starts: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        runs = [np.hstack([p, np.roll(p, 1, axis=0)]) for p in self.polygons]
        edges = np.vstack(runs) if runs else np.zeros((0, 4))
        starts = np.cumsum([0] + [len(r) for r in runs[:-1]]).astype(int) if runs else np.zeros(0, dtype=int)
        object.__setattr__(self, "_poly_edges", edges)
        object.__setattr__(self, "_poly_starts", starts)

    def _polygon_crossings(self, points: np.ndarray) -> np.ndarray:
        """(n, polygons) even-odd inside flags, all polygons in one pass."""
        x1, y1, x2, y2 = self._poly_edges.T
        px, py = points[:, 0:1], points[:, 1:2]
        with np.errstate(invalid="ignore", divide="ignore"):
            crosses = ((y1 > py) != (y2 > py)) & (px < x1 + (py - y1) * (x2 - x1) / (y2 - y1))
        return np.add.reduceat(crosses.astype(np.int32), self._poly_starts, axis=1) % 2 == 1

    def inside_polygons(self, points: np.ndarray) -> np.ndarray:
        """Whether each (n, 2) point lies inside any polygon."""
        if not len(self._poly_edges):
            return np.zeros(len(points), dtype=bool)
        return self._polygon_crossings(points).any(axis=1)

    @classmethod
    def from_world(cls, world: World) -> "ObstacleSet":
        circles = np.array([(c.x_m, c.y_m, c.radius_m) for c in world.circles], dtype=float).reshape(-1, 3)
        segments = np.array(world.segments, dtype=float).reshape(-1, 4)
        polygons = tuple(np.array(p.points, dtype=float) for p in world.polygons)
        b = world.bounds
        box = None if b is None else (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m)
        return cls(circles, segments, polygons, box, bool(b is not None and b.walls_at_bounds))

    def with_circles(self, circles: np.ndarray) -> "ObstacleSet":
        return ObstacleSet(np.vstack([self.circles, np.asarray(circles, float).reshape(-1, 3)]), self.segments,
                           self.polygons, self.box, self.walls_at_bounds)

    def with_segments(self, segments: np.ndarray) -> "ObstacleSet":
        return ObstacleSet(self.circles, np.vstack([self.segments, np.asarray(segments, float).reshape(-1, 4)]),
                           self.polygons, self.box, self.walls_at_bounds)

    @property
    def count(self) -> int:
        return len(self.circles) + len(self.segments)

    def sampling_box(self, radius_m: float) -> tuple[float, float, float, float]:
        """Where a robot centre may be: the bounds, shrunk by the radius when they are walls."""
        if self.box is None:
            raise ValueError("a world without bounds has no sampling region")
        x0, x1, y0, y1 = self.box
        inset = radius_m if self.walls_at_bounds else 0.0
        return (x0 + inset, x1 - inset, y0 + inset, y1 - inset)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (m) from each of the (n, 2) points to the nearest obstacle; negative inside."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        best = np.full(len(points), np.inf)
        px, py = points[:, 0:1], points[:, 1:2]
        if len(self.circles):
            c = self.circles
            best = np.minimum(best, (np.hypot(px - c[:, 0], py - c[:, 1]) - c[:, 2]).min(axis=1))
        if len(self.segments):
            s = self.segments
            best = np.minimum(best, _point_segment_distance(px, py, s[:, 0], s[:, 1], s[:, 2], s[:, 3]).min(axis=1))
        if self.polygons:
            # As World.clearance: each polygon's own signed distance, negative inside it.
            e = self._poly_edges
            d = _point_segment_distance(px, py, e[:, 0], e[:, 1], e[:, 2], e[:, 3])
            own = np.minimum.reduceat(d, self._poly_starts, axis=1)
            best = np.minimum(best, np.where(self._polygon_crossings(points), -own, own).min(axis=1))
        if self.walls_at_bounds and self.box is not None:
            x0, x1, y0, y1 = self.box
            outside = (points[:, 0] < x0) | (points[:, 0] > x1) | (points[:, 1] < y0) | (points[:, 1] > y1)
            best = np.where(outside, -np.abs(best), best)
        return best

    def segments_clear(self, p: np.ndarray, q: np.ndarray, radius_m: float) -> np.ndarray:
        """For each segment p[i]-q[i]: True when a disc of radius_m swept along it touches no obstacle.

        Exact: the swept disc hits a circle when the segment passes within r + radius_m of its centre,
        and a wall or polygon edge when the two segments come within radius_m. A segment wholly inside
        a polygon crosses no edge; its end points are checked by clearance, so callers pass end points
        that are themselves clear (roadmap nodes always are).
        """
        p = np.asarray(p, dtype=float).reshape(-1, 2)
        q = np.asarray(q, dtype=float).reshape(-1, 2)
        ok = np.ones(len(p), dtype=bool)
        for start in range(0, len(p), _BLOCK):
            a, b = p[start:start + _BLOCK], q[start:start + _BLOCK]
            block_ok = np.ones(len(a), dtype=bool)
            if len(self.circles):
                c = self.circles
                d = _point_segment_distance(c[:, 0], c[:, 1], a[:, 0:1], a[:, 1:2], b[:, 0:1], b[:, 1:2])
                block_ok &= (d > c[:, 2] + radius_m).all(axis=1)
            if len(self.segments):
                s = self.segments
                d = segment_segment_distance(a[:, None, :], b[:, None, :], s[None, :, 0:2], s[None, :, 2:4])
                block_ok &= (d > radius_m).all(axis=1)
            ok[start:start + _BLOCK] = block_ok
        return ok
