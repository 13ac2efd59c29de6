"""The robot's route from the cloud's roadmap: a followable path, and the avoidance planner that reports what it finds.

`route_path(waypoints)` turns a plan's few waypoints into a path the controller can follow
(points every 2 cm, corners rounded by a running mean). `CloudRoute` wraps the sonar
avoidance planner (host/planner/avoidance.py) for the control session. The route already keeps
clear of the obstacles the map knows, so an echo from one of them (within the cone's width of
its surface) is not news: the avoidance planner sees only the others, the ones the map does not
know, and reacts to those alone. Each cycle CloudRoute hands the echo points found since the
last cycle to the cloud client (report_points: deque appends, sent by the client's own thread)
and tells the client where the robot is (query: one reference store).

The robot keeps the route it started with, whatever the service does meanwhile; a safe stop
of the avoidance planner (a blocked detour, an obstacle too close to pass) stands. Nothing here
waits on the network.
"""
from __future__ import annotations

import math

from host.planner.drawn import resample, smooth
from host.planner.obstacles import echo_point

STEP_M = 0.02
SMOOTH_PASSES = 6          # three-point means: rounds a corner over ~10 cm, moving it inward by < 2 cm
REPORT_RANGE_M = 1.5       # echoes beyond this are too uncertain across the 11-degree cone to report
REPORT_RADIUS_M = 0.05
KNOWN_WITHIN_M = 0.05      # plus the cone's half-width at the echo's range: an echo of a mapped obstacle
CONE_SPREAD = math.tan(math.radians(5.5))


def route_path(waypoints, step_m: float = STEP_M, passes: int = SMOOTH_PASSES) -> list[tuple[float, float]]:
    points = [(float(x), float(y)) for x, y in waypoints]
    if len(points) < 2 or sum(math.dist(a, b) for a, b in zip(points, points[1:])) < 2 * step_m:
        raise ValueError(f"a route needs two points at least {2 * step_m:g} m apart")
    return smooth(resample(points, step_m), passes)


def straight(start, goal) -> list[tuple[float, float]]:
    return [tuple(map(float, start)), tuple(map(float, goal))]


class CloudRoute:
    """Looks like the AvoidancePlanner it wraps (reference, end_s, mode, stopped, events, hits, obstacles)."""

    def __init__(self, planner, client, goal, robot, known_world=None, report_range_m: float = REPORT_RANGE_M,
                 report_radius_m: float = REPORT_RADIUS_M):
        self.planner, self.client, self.goal = planner, client, (float(goal[0]), float(goal[1]))
        self.known = known_world   # sim_device World of the map the route was planned on (its clearance())
        self.sensors, self.mount = robot.sonar.angles_rad, robot.sonar.mount_radius_m
        self.report_range_m, self.report_radius_m = report_range_m, report_radius_m
        self.reported = 0
        self.known_echoes = 0
        self._seen = 0

    def __getattr__(self, name):  # reference, end_s, mode, stopped, events, hits, obstacles, ...
        return getattr(self.planner, name)

    def _is_known(self, pose, sensor: int, distance_m: float) -> bool:
        point, _ = echo_point(pose, self.sensors[sensor], self.mount, distance_m)
        return self.known.clearance(*point) <= KNOWN_WITHIN_M + CONE_SPREAD * distance_m

    def update(self, t: float, pose, sonar_sensor, sonar_cm, new_reading: bool) -> None:
        if (new_reading and self.known is not None and sonar_sensor is not None and sonar_cm is not None
                and self._is_known(pose, sonar_sensor, sonar_cm / 100.0)):
            new_reading = False
            self.known_echoes += 1
        self.planner.update(t, pose, sonar_sensor, sonar_cm, new_reading)
        if self.client is None:
            return
        hits = self.planner.hits
        if len(hits) > self._seen:
            near = [p for p in hits[self._seen:] if math.dist(p, (pose[0], pose[1])) <= self.report_range_m]
            self._seen = len(hits)
            if near:
                self.client.report_points(near, self.report_radius_m)
                self.reported += len(near)
        self.client.query((pose[0], pose[1]), self.goal)

