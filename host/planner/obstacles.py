"""Obstacles as the sonars see them: echo points from readings, clustered into circles."""
from __future__ import annotations

import math
from dataclasses import dataclass, field


CONE_HALF_TAN = math.tan(math.radians(11.0 / 2))  # the PING))) cone, paper section VI


@dataclass
class Obstacle:
    """A circle fitted to the echo points: centre behind the nearest point, radius at least the
    assumed one, grown to cover every point seen."""
    points: list = field(default_factory=list)
    assumed_radius_m: float = 0.18
    x_m: float = 0.0
    y_m: float = 0.0
    radius_m: float = 0.18

    def add(self, point, from_xy) -> None:
        self.points.append(point)
        # Where in its cone the echo came from is unknown: sideways it may be off by the cone's
        # half-width at that range. The nearest echo bounds it best.
        rng = math.hypot(point[0] - from_xy[0], point[1] - from_xy[1])
        self.uncertainty_m = min(self.uncertainty_m, rng * CONE_HALF_TAN)
        # The sonar sees the near surface: the centre lies an assumed radius beyond it, along the
        # ray from the robot. Averaged over the echoes.
        cx = cy = 0.0
        for (px, py), (fx, fy) in zip(self.points, self._froms + [from_xy]):
            d = math.hypot(px - fx, py - fy) or 1.0
            cx += px + (px - fx) / d * self.assumed_radius_m
            cy += py + (py - fy) / d * self.assumed_radius_m
        self._froms.append(from_xy)
        n = len(self.points)
        self.x_m, self.y_m = cx / n, cy / n
        spread = max(math.hypot(px - self.x_m, py - self.y_m) for px, py in self.points)
        self.radius_m = max(self.assumed_radius_m, spread)

    def __post_init__(self):
        self._froms: list = []
        self.radius_m = self.assumed_radius_m
        self.uncertainty_m = float("inf")

    @property
    def origins(self) -> list:
        """Where the sensor was for each point, in order."""
        return self._froms

    def near(self, point, within_m: float) -> bool:
        return math.hypot(point[0] - self.x_m, point[1] - self.y_m) <= self.radius_m + within_m

    def explains(self, point, from_xy, within_m: float) -> bool:
        """Whether this disc, seen from from_xy, would give an echo at point's range within
        within_m: its centre inside the cone (widened by the disc's half-angle), its near side
        at that range. A far echo lies anywhere across its cone: up to 0.19 m aside at 2 m, too
        far from its obstacle's fitted disc for near() to join them."""
        ax, ay = point[0] - from_xy[0], point[1] - from_xy[1]
        rng = math.hypot(ax, ay)
        cx, cy = self.x_m - from_xy[0], self.y_m - from_xy[1]
        dist = math.hypot(cx, cy)
        if rng <= 0.0 or dist <= self.radius_m:
            return False
        off = abs(math.atan2(ax * cy - ay * cx, ax * cx + ay * cy))
        if off > math.atan(CONE_HALF_TAN) + math.asin(self.radius_m / dist):
            return False
        # The near side when the centre is in the cone; only its edge, out to the tangent point.
        return dist - self.radius_m - within_m <= rng <= math.sqrt(dist * dist - self.radius_m ** 2) + within_m


def echo_point(pose, sensor_angle_rad: float, mount_radius_m: float, distance_m: float):
    """World position of the surface that echoed, and of the sensor."""
    x, y, phi = pose
    a = phi + sensor_angle_rad
    sx, sy = x + mount_radius_m * math.cos(a), y + mount_radius_m * math.sin(a)
    return (sx + distance_m * math.cos(a), sy + distance_m * math.sin(a)), (sx, sy)
