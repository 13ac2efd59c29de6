"""Before a run on a known map: where the track, placed where the robot starts, runs into a mapped obstacle."""
from __future__ import annotations

import math
from dataclasses import dataclass

from host.world.geometry import point_in_polygon, point_segment_distance

STEP_M = 0.01  # the track is checked at points this far apart


@dataclass(frozen=True)
class Blocked:
    """A stretch of track on which the robot's disc would touch one mapped obstacle."""
    what: str  # the obstacle, named as the world file gives it
    from_m: float  # along the track
    to_m: float
    at_xy_m: tuple[float, float]  # the track's point deepest in it


def _features(world):
    """(name, signed distance from a point to its surface) of every obstacle and wall of the map."""
    for c in world.circles:
        yield (f"the circle of radius {c.radius_m:.2f} m at ({c.x_m:.2f}, {c.y_m:.2f}) m",
               lambda x, y, c=c: math.hypot(x - c.x_m, y - c.y_m) - c.radius_m)
    for k, p in enumerate(world.polygons, 1):
        cx, cy = (sum(v[i] for v in p.points) / len(p.points) for i in (0, 1))

        def polygon(x, y, p=p):
            d = min(point_segment_distance(x, y, *e) for e in p.edges())
            return -d if point_in_polygon(x, y, p.points) else d
        yield f"polygon {k} (centred at ({cx:.2f}, {cy:.2f}) m)", polygon
    for w in world.walls:
        yield (f"the wall ({w.x1_m:.2f}, {w.y1_m:.2f})-({w.x2_m:.2f}, {w.y2_m:.2f}) m",
               lambda x, y, w=w: point_segment_distance(x, y, w.x1_m, w.y1_m, w.x2_m, w.y2_m))
    b = world.bounds
    if b is not None and b.walls_at_bounds:
        yield ("the room's walls", lambda x, y: min(x - b.x_min_m, b.x_max_m - x, y - b.y_min_m, b.y_max_m - y))


def _samples(path_xy):
    """(arc length, x, y) along the polyline every STEP_M, its corners included."""
    s = 0.0
    yield 0.0, *path_xy[0]
    for (ax, ay), (bx, by) in zip(path_xy, path_xy[1:]):
        length = math.hypot(bx - ax, by - ay)
        n = max(1, math.ceil(length / STEP_M))
        for i in range(1, n + 1):
            f = i / n
            yield s + f * length, ax + f * (bx - ax), ay + f * (by - ay)
        s += length


def blocked_stretches(world, path_xy, robot_radius_m: float) -> list[Blocked]:
    """Every stretch of the placed track along which the robot's disc would touch a mapped obstacle
    or wall, in the order met."""
    samples = list(_samples(list(path_xy)))
    found = []
    for name, distance in _features(world):
        start = deepest = None
        for s, x, y in samples + [(math.inf, math.nan, math.nan)]:
            d = distance(x, y) if math.isfinite(s) else math.inf
            if d < robot_radius_m:
                if start is None:
                    start, deepest = s, (d, x, y)
                elif d < deepest[0]:
                    deepest = (d, x, y)
                end = s
            elif start is not None:
                found.append(Blocked(name, start, end, (deepest[1], deepest[2])))
                start = None
    return sorted(found, key=lambda b: b.from_m)
