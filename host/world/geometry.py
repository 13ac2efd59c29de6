"""Plane geometry of worlds: distances, point-in-polygon and simple-polygon checks."""
from __future__ import annotations

import math

Point = tuple[float, float]
Segment = tuple[float, float, float, float]


def point_segment_distance(px: float, py: float, x1: float, y1: float, x2: float, y2: float) -> float:
    """Euclidean distance from (px, py) to the closed segment (x1, y1)-(x2, y2)."""
    ex = x2 - x1
    ey = y2 - y1
    wx = px - x1
    wy = py - y1
    length2 = ex * ex + ey * ey
    if length2 > 0.0:
        u = (wx * ex + wy * ey) / length2
        if u > 1.0:
            u = 1.0
        elif u < 0.0:
            u = 0.0
        wx -= u * ex
        wy -= u * ey
    return math.hypot(wx, wy)


def signed_area(points: tuple[Point, ...]) -> float:
    """Shoelace area: positive for a counter-clockwise polygon."""
    total = 0.0
    n = len(points)
    for i in range(n):
        x1, y1 = points[i]
        x2, y2 = points[(i + 1) % n]
        total += x1 * y2 - x2 * y1
    return 0.5 * total


def point_in_polygon(px: float, py: float, points: tuple[Point, ...]) -> bool:
    """Even-odd crossing test; points on the boundary may go either way (their distance is 0)."""
    inside = False
    n = len(points)
    x2, y2 = points[n - 1]
    for i in range(n):
        x1, y1 = points[i]
        if (y1 > py) != (y2 > py):
            x_cross = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
            if px < x_cross:
                inside = not inside
        x2, y2 = x1, y1
    return inside


def _orientation(a: Point, b: Point, c: Point) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment(a: Point, b: Point, p: Point) -> bool:
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def segments_touch(a: Point, b: Point, c: Point, d: Point) -> bool:
    """Whether the closed segments ab and cd share at least one point."""
    o1 = _orientation(a, b, c)
    o2 = _orientation(a, b, d)
    o3 = _orientation(c, d, a)
    o4 = _orientation(c, d, b)
    if ((o1 > 0 > o2) or (o1 < 0 < o2)) and ((o3 > 0 > o4) or (o3 < 0 < o4)):
        return True
    return ((o1 == 0 and _on_segment(a, b, c)) or (o2 == 0 and _on_segment(a, b, d))
            or (o3 == 0 and _on_segment(c, d, a)) or (o4 == 0 and _on_segment(c, d, b)))


def first_self_crossing(points: tuple[Point, ...]) -> tuple[int, int] | None:
    """Indices (i, j) of two edges that make the polygon non-simple, or None if it is simple.

    Edge i runs from points[i] to points[i+1]. Adjacent edges may only share their common
    vertex; they fail when they fold back onto each other (collinear overlap).
    """
    n = len(points)
    edges = [(points[i], points[(i + 1) % n]) for i in range(n)]
    for i in range(n):
        a, b = edges[i]
        if a == b:
            return (i, i)
        for j in range(i + 1, n):
            c, d = edges[j]
            adjacent = j == i + 1 or (i == 0 and j == n - 1)
            if not adjacent:
                if segments_touch(a, b, c, d):
                    return (i, j)
                continue
            # The shared vertex is allowed; a fold-back puts the far end of one edge on the other.
            shared, far_i, far_j = (b, a, d) if j == i + 1 else (a, b, c)
            if (_orientation(far_i, shared, far_j) == 0
                    and ((far_j[0] - shared[0]) * (far_i[0] - shared[0])
                         + (far_j[1] - shared[1]) * (far_i[1] - shared[1])) > 0):
                return (i, j)
    return None


def box_segments(x_min: float, x_max: float, y_min: float, y_max: float) -> tuple[Segment, ...]:
    """The four sides of an axis-aligned box, counter-clockwise."""
    return ((x_min, y_min, x_max, y_min), (x_max, y_min, x_max, y_max),
            (x_max, y_max, x_min, y_max), (x_min, y_max, x_min, y_min))
