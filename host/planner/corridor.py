"""What the avoidance planner asks of its obstacles: do they reach the robot's corridor, which side, how far out."""
from __future__ import annotations

import math

import numpy as np

from host.control.base import wrap_angle
from host.planner.obstacles import CONE_HALF_TAN, Obstacle


class CorridorQueries:
    """Mixed into AvoidancePlanner: reads its track, current path, obstacles, latest readings
    and the robot's radius, margin, safety distance and sonar mount."""

    def _reaches(self, o: Obstacle, s_robot: float) -> bool:
        """Whether the obstacle's disc reaches into the corridor of the path followed now, ahead."""
        return self._ahead_in_corridor(o, s_robot) is not None

    def _ahead_in_corridor(self, o: Obstacle, s_robot: float, inside_m: float = 0.0) -> float | None:
        """How far ahead the obstacle's near side is, if its disc, and one of its echoes, reach
        into the corridor of the path followed now within the safety distance (less inside_m)."""
        s_o, lat = self.current.locate((o.x_m, o.y_m))
        ahead = s_o - o.radius_m - s_robot
        if (abs(lat) < self.r_robot + self.margin + o.radius_m and 0.0 < ahead < self.safety + self.mount - inside_m
                and self._points_reach(o)):
            return ahead
        return None

    def _points_reach(self, o: Obstacle) -> bool:
        """Whether an echo of the obstacle may lie in the corridor the robot's disc sweeps along the
        path followed now, given where across its cone it came from. The disc fitted to a wall's
        echoes reaches far beyond the wall; its points tell a wall beside the path from an
        obstacle on it."""
        if not o.points:
            return False
        corridor = self.r_robot + self.margin / 2
        points, origins = np.asarray(o.points, dtype=float), np.asarray(o.origins, dtype=float)
        across = np.hypot(*(points - origins).T) * CONE_HALF_TAN
        return bool(np.any(self.current.distances(points) - across < corridor))

    def _blocking(self, s_robot: float, inside_m: float = 0.0):
        """The nearest known obstacle that reaches into the robot's corridor within the safety
        distance (less inside_m) ahead, or None."""
        best = None
        for o in self.obstacles:
            ahead = self._ahead_in_corridor(o, s_robot, inside_m)
            if ahead is not None and (best is None or ahead < best[0]):
                best = (ahead, o)
        return None if best is None else best[1]

    # ---- detours and stops ---------------------------------------------------------------
    def _choose_side(self, obstacle: Obstacle, motion: float) -> int:
        """+1 to pass on the left of the direction of motion, -1 on the right: away from the
        obstacle's offset, or for one on the line the paper's sensor pairs."""
        _, lateral = self.track.locate((obstacle.x_m, obstacle.y_m))
        if abs(lateral) > max(0.03, obstacle.uncertainty_m / 2):
            side = -1 if lateral > 0 else 1
        else:
            left = self.latest.get(self._sensor_towards(motion + math.radians(60)))
            right = self.latest.get(self._sensor_towards(motion - math.radians(60)))
            # Free beyond the widest detour's reach along the pair's rays is free enough: a wall
            # 1.5 m aside must not pick the side when either would do.
            reach = (self.max_offset + self.r_robot + self.margin) / math.sin(math.radians(60)) - self.mount
            left = reach if left is None else min(left, reach)
            right = reach if right is None else min(right, reach)
            side = 1 if left >= right else -1
        return side

    def _sensor_towards(self, world_angle: float) -> int:
        heading = self._heading
        return min(range(len(self.sensors)), key=lambda i: abs(wrap_angle(heading + self.sensors[i] - world_angle)))

    def _need(self, obstacle: Obstacle, side: int) -> float:
        _, lat_obs = self.track.locate((obstacle.x_m, obstacle.y_m))
        return side * lat_obs + obstacle.radius_m + self.r_robot + self.margin + min(obstacle.uncertainty_m, 0.15)
