"""A world as frozen dataclasses, with the geometry that clearance, ranging and collisions use."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from host.world.geometry import box_segments, point_in_polygon, point_segment_distance

Segment = tuple[float, float, float, float]


@dataclass(frozen=True)
class Pose:
    x_m: float
    y_m: float
    heading_deg: float = 0.0

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)


@dataclass(frozen=True)
class Bounds:
    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    walls_at_bounds: bool = False

    def contains(self, x: float, y: float) -> bool:
        return self.x_min_m <= x <= self.x_max_m and self.y_min_m <= y <= self.y_max_m

    def segments(self) -> tuple[Segment, ...]:
        return box_segments(self.x_min_m, self.x_max_m, self.y_min_m, self.y_max_m)


@dataclass(frozen=True)
class Circle:
    x_m: float
    y_m: float
    radius_m: float


@dataclass(frozen=True)
class Polygon:
    """A simple polygon; its points are stored counter-clockwise whatever order the file used."""

    points: tuple[tuple[float, float], ...]

    def edges(self) -> tuple[Segment, ...]:
        pts = self.points
        return tuple((*pts[i], *pts[(i + 1) % len(pts)]) for i in range(len(pts)))


@dataclass(frozen=True)
class Wall:
    """A zero-thickness wall segment."""

    x1_m: float
    y1_m: float
    x2_m: float
    y2_m: float


@dataclass(frozen=True)
class Track:
    """A straight reference track from `from_m` to `to_m` (the file's `from` and `to`)."""

    from_m: tuple[float, float]
    to_m: tuple[float, float]

    @property
    def length_m(self) -> float:
        return math.dist(self.from_m, self.to_m)

    @property
    def heading_rad(self) -> float:
        return math.atan2(self.to_m[1] - self.from_m[1], self.to_m[0] - self.from_m[0])


@dataclass(frozen=True)
class World:
    name: str
    description: str
    start: Pose
    source: str = "<memory>"
    goal: Pose | None = None
    bounds: Bounds | None = None
    track: Track | None = None
    circles: tuple[Circle, ...] = ()
    polygons: tuple[Polygon, ...] = ()
    walls: tuple[Wall, ...] = ()
    # Flat geometry, computed once: every polygon edge, wall and bound wall as (x1, y1, x2, y2).
    segments: tuple[Segment, ...] = field(init=False, repr=False, compare=False)
    _polygon_edges: tuple[tuple[Segment, ...], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        polygon_edges = tuple(polygon.edges() for polygon in self.polygons)
        segs: list[Segment] = [edge for edges in polygon_edges for edge in edges]
        segs.extend((w.x1_m, w.y1_m, w.x2_m, w.y2_m) for w in self.walls)
        if self.bounds is not None and self.bounds.walls_at_bounds:
            segs.extend(self.bounds.segments())
        object.__setattr__(self, "segments", tuple(segs))
        object.__setattr__(self, "_polygon_edges", polygon_edges)

    def clearance(self, x: float, y: float) -> float:
        """Signed distance (m) from (x, y) to the nearest obstacle surface; negative inside one.

        Walls have no thickness, so their clearance is never negative. With walls at the
        bounds, everything outside the bounds counts as solid. With no obstacle: +inf.
        """
        best = math.inf
        for c in self.circles:
            d = math.hypot(x - c.x_m, y - c.y_m) - c.radius_m
            if d < best:
                best = d
        for polygon, edges in zip(self.polygons, self._polygon_edges):
            d = min(point_segment_distance(x, y, *edge) for edge in edges)
            if point_in_polygon(x, y, polygon.points):
                d = -d
            if d < best:
                best = d
        for w in self.walls:
            d = point_segment_distance(x, y, w.x1_m, w.y1_m, w.x2_m, w.y2_m)
            if d < best:
                best = d
        b = self.bounds
        if b is not None and b.walls_at_bounds:
            if b.contains(x, y):
                d = min(x - b.x_min_m, b.x_max_m - x, y - b.y_min_m, b.y_max_m - y)
            else:
                dx = max(b.x_min_m - x, 0.0, x - b.x_max_m)
                dy = max(b.y_min_m - y, 0.0, y - b.y_max_m)
                d = -math.hypot(dx, dy)
            if d < best:
                best = d
        return best
