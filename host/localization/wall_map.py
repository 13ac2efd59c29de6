"""The fixtures a user knows of (walls, furniture) and the sonar range the host expects to read from them.

The host's own measurement model of a PING))) against a known map, kept apart from the
emulator's ray caster (sim_device/sonar_model.py) on purpose: the localizer must work from
what the host knows of a sensor (its cone, range and an incidence limit from config), not
from the simulation's internals. For a flat surface the nearest echo in a cone is along the
surface's normal when the normal lies inside the cone, else along the cone's edge nearest to
it; a round fixture echoes from its nearest point. So the rays that can be nearest are few:
both edges, the axis, each normal inside the cone and each circle's centre direction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class WallMap:
    segments: tuple[tuple[float, float, float, float], ...]  # (x1, y1, x2, y2), m
    circles: tuple[tuple[float, float, float], ...] = ()       # (x, y, radius), m
    source: str = "<memory>"

    @classmethod
    def from_world(cls, world, walls_only: bool = False) -> "WallMap":
        """Every fixture of a world file (scenarios/*.toml): its walls, bound walls, polygons and
        circles; with walls_only, its walls and bound walls alone (the rest are obstacles the
        robot is to find, not to know)."""
        if walls_only:
            segments = [(w.x1_m, w.y1_m, w.x2_m, w.y2_m) for w in world.walls]
            if world.bounds is not None and world.bounds.walls_at_bounds:
                segments.extend(world.bounds.segments())
            return cls(tuple(segments), (), world.source)
        return cls(tuple(world.segments), tuple((c.x_m, c.y_m, c.radius_m) for c in world.circles), world.source)

    @property
    def empty(self) -> bool:
        return not self.segments and not self.circles

    def expected_range(self, sx: float, sy: float, theta: float, half_cone_rad: float, max_range_m: float,
                       cos_max_incidence: float, cos_trusted_incidence: float | None = None) -> float | None:
        """The nearest echo (m) a sensor at (sx, sy) looking along theta expects, or None when no
        fixture echoes within max_range_m (none in the cone, or all met beyond the incidence
        limit), or when the nearest echo comes off a surface met further from its normal than
        the trusted incidence: near the limit whether it echoes at all is a guess."""
        lo, hi = theta - half_cone_rad, theta + half_cone_rad
        angles = [lo, theta, hi]
        for x1, y1, x2, y2 in self.segments:
            ex, ey = x2 - x1, y2 - y1
            # The direction from the sensor to the segment's line along its normal.
            nx, ny = ey, -ex
            if (x1 - sx) * nx + (y1 - sy) * ny < 0.0:
                nx, ny = -nx, -ny
            normal = math.atan2(ny, nx)
            offset = math.remainder(normal - theta, math.tau)
            if abs(offset) <= half_cone_rad:
                angles.append(theta + offset)
        for cx, cy, _ in self.circles:
            offset = math.remainder(math.atan2(cy - sy, cx - sx) - theta, math.tau)
            if abs(offset) <= half_cone_rad:
                angles.append(theta + offset)
        nearest, nearest_cos = math.inf, 1.0
        for a in angles:
            d, cos_incidence = self._first_echo(sx, sy, math.cos(a), math.sin(a), cos_max_incidence)
            if d < nearest:
                nearest, nearest_cos = d, cos_incidence
        if nearest > max_range_m:
            return None
        if cos_trusted_incidence is not None and nearest_cos < cos_trusted_incidence:
            return None
        return nearest

    def _first_echo(self, sx: float, sy: float, dx: float, dy: float, cos_max: float) -> tuple[float, float]:
        """Distance to the first surface on the ray, if it echoes (met within the incidence
        limit), and the cosine of the angle it is met at."""
        best, best_cos = math.inf, 0.0
        for x1, y1, x2, y2 in self.segments:
            ex, ey = x2 - x1, y2 - y1
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue
            ax, ay = x1 - sx, y1 - sy
            t = (ax * ey - ay * ex) / denom
            u = (ax * dy - ay * dx) / denom
            if 0.0 < t < best and 0.0 <= u <= 1.0:
                best, best_cos = t, abs(denom) / math.hypot(ex, ey)
        for cx, cy, r in self.circles:
            wx, wy = cx - sx, cy - sy
            b = wx * dx + wy * dy
            disc = b * b - (wx * wx + wy * wy - r * r)
            if b <= 0.0 or disc < 0.0:
                continue
            t = b - math.sqrt(disc)
            if 0.0 < t < best:
                best, best_cos = t, math.sqrt(disc) / r
        return (best, best_cos) if best_cos >= cos_max else (math.inf, best_cos)
