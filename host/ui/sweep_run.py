"""The ultrasonic view's sweep: the paper's 15-degree steps at rest, run through host/run, its echoes merged into one scan."""
from __future__ import annotations

import math

from host.planner.sweep import StationarySweep

MAX_SCAN_POINTS = 2000


class SweepReference(StationarySweep):
    """StationarySweep as a run's reference: drawn at the origin (the run places it where the robot
    stands), with the two-point path a standing reference has (placed(), session.py)."""

    name = "sweep"
    length_m = 0.0

    def __init__(self, robot, cfg):
        super().__init__((0.0, 0.0), 0.0, math.radians(cfg["avoidance.stationary_sweep_step_deg"]),
                         int(cfg["avoidance.stationary_sweep_steps"]), len(robot.sonar.angles_rad) * robot.sonar.spacing_s,
                         robot.limits.max_yaw_rate_rad_s)
        self.points = [(0.0, 0.0), (1e-3, 0.0)]


class Scan:
    """Every echo of the sweep as a point in the world: the sensor's ray from the pose at that sample."""

    def __init__(self, robot):
        self.angles, self.mount = robot.sonar.angles_rad, robot.sonar.mount_radius_m
        self.points: list[tuple[float, float]] = []

    def add(self, row) -> None:
        sensor, distance = row.get("sonar_sensor"), row.get("sonar_m")
        if sensor is None or distance is None or not 0 <= sensor < len(self.angles) or len(self.points) >= MAX_SCAN_POINTS:
            return
        x, y, heading = row["x_m"], row["y_m"], row["heading_rad"]
        a = heading + self.angles[sensor]
        reach = self.mount + distance
        self.points.append((round(x + reach * math.cos(a), 3), round(y + reach * math.sin(a), 3)))
