"""The robot's route from the cloud's roadmap: a followable path, and the avoidance planner that reports what it finds.

`route_path(waypoints)` turns a plan's few waypoints into a path the controller can follow
(points every 2 cm, corners rounded by a running mean). `CloudRoute` wraps the sonar
avoidance planner (host/planner/avoidance.py) for the control session. The route already keeps
clear of the obstacles the map knows, so an echo from one of them (within the cone's width of
its surface) is not news: the avoidance planner sees only the others, the ones the map does not
know, and reacts to those alone. Each cycle CloudRoute hands the echo points found since the
last cycle to the cloud client (report_points: deque appends, sent by the client's own thread)
and tells the client where the robot is (query: one reference store).

The robot keeps its route whatever the service does meanwhile, and the ellipse detour deals
with what it meets on the way. When a detour cannot pass (the avoidance planner's safe stop: a
blocked detour, an obstacle too close to pass), the route is repaired: the robot stands, asks the
client for a fresh plan from where it stands (the client has pruned the roadmap's edges the
reported echoes cut) and, once it comes, follows it; echoes of what that plan was made around
are no longer news. Without a path, or without an answer within REPAIR_WAIT_S, the stop stands
with its reason. Nothing here waits on the network.
"""
from __future__ import annotations

import math
import time

import numpy as np

from host.cloud.shared.geometry import ObstacleSet
from host.control.base import RefPoint
from host.planner.drawn import resample, smooth
from host.planner.obstacles import echo_point

STEP_M = 0.02
SMOOTH_PASSES = 6          # three-point means: rounds a corner over ~10 cm, moving it inward by < 2 cm
REPORT_RANGE_M = 1.5       # echoes beyond this are too uncertain across the 11-degree cone to report
REPORT_RADIUS_M = 0.05
KNOWN_WITHIN_M = 0.05      # plus the cone's half-width at the echo's range: an echo of a mapped obstacle
CONE_SPREAD = math.tan(math.radians(5.5))
# A stopped robot waits this long for a repaired route (a query takes ~2-5 ms), on the robot's
# clock and on the wall clock both: the client's threads run on the wall clock, and an emulator
# run with --no-pace makes robot time pass ~40x faster.
REPAIR_WAIT_S = 3.0
MAX_REPAIRS = 20           # then the stop stands: a workspace the roadmap keeps being wrong about


def route_path(waypoints, step_m: float = STEP_M, passes: int = SMOOTH_PASSES) -> list[tuple[float, float]]:
    points = [(float(x), float(y)) for x, y in waypoints]
    if len(points) < 2 or sum(math.dist(a, b) for a, b in zip(points, points[1:])) < 2 * step_m:
        raise ValueError(f"a route needs two points at least {2 * step_m:g} m apart")
    return smooth(resample(points, step_m), passes)


def straight(start, goal) -> list[tuple[float, float]]:
    return [tuple(map(float, start)), tuple(map(float, goal))]


class CloudRoute:
    """The Planner (host/planner/interface.py) of a cloud route: the AvoidancePlanner it wraps, repaired when blocked.

    Every member of the protocol is delegated to the inner planner by name, some changed by the
    repair (stopped, mode, end_s, update); beyond it, a run reads known_echoes, reported, repairs
    and repair_ms (robot/run.py).
    """

    def __init__(self, planner, client, goal, robot, known_world=None, report_range_m: float = REPORT_RANGE_M,
                 report_radius_m: float = REPORT_RADIUS_M, repair_wait_s: float = REPAIR_WAIT_S):
        self.planner, self.client, self.goal = planner, client, (float(goal[0]), float(goal[1]))
        self.known = known_world   # host.world World of the map the route was planned on (its clearance())
        self._known_set = None if known_world is None else ObstacleSet.from_world(known_world)
        self.pass_m = robot.body.radius_m + planner.margin / 2   # a detour passing closer than this is refused
        self.sensors, self.mount = robot.sonar.angles_rad, robot.sonar.mount_radius_m
        self.report_range_m, self.report_radius_m = report_range_m, report_radius_m
        self.repair_wait_s = repair_wait_s
        self.known_echoes = 0
        self.repairs = 0
        self.repair_ms: list[float] = []     # stop to new route, in MCU time
        self._seen = 0
        self._sent: list[tuple[float, float]] = []
        self._accounted = np.zeros((0, 2))   # reported points the current route was planned around
        self._asked: int | None = None
        self._asking_with = 0                 # how many of _sent had been reported when the repair was asked
        self._waiting_since: float | None = None
        self._final = False                  # a repair was refused: the stop stands

    @property
    def reported(self) -> int:
        return len(self._sent)

    # -- the Planner protocol, delegated to the inner planner ------------------------------------------

    @property
    def events(self) -> list:
        return self.planner.events

    @property
    def hits(self) -> list:
        return self.planner.hits

    @property
    def obstacles(self) -> list:
        return self.planner.obstacles

    def reference(self, t: float) -> RefPoint:
        return self.planner.reference(t)

    def sonar_order(self, t: float, pose) -> tuple[int, ...] | None:
        return self.planner.sonar_order(t, pose)

    @property
    def clock_rate(self) -> float:
        return self.planner.clock_rate

    @clock_rate.setter
    def clock_rate(self, rate: float) -> None:
        # Set by the session each cycle; the planner's detours read it (its wheels at their limit).
        self.planner.clock_rate = rate

    @property
    def stopped(self) -> str | None:
        """The stop's reason once it stands: not while the robot looks round or waits for a repair."""
        if self._waiting_since is not None or self._repairable():
            return None
        return self.planner.stopped

    def _repairable(self) -> bool:
        return bool(self.planner.stopped) and not self._final and self.client is not None and self.repairs < MAX_REPAIRS

    @property
    def mode(self) -> str:
        return "repair" if self._waiting_since is not None else self.planner.mode

    @property
    def end_s(self) -> float:
        if self._waiting_since is not None:
            return float("inf")  # until the repair comes or the wait ends
        return self.planner.end_s

    def _is_known(self, pose, sensor: int, distance_m: float) -> bool:
        point, _ = echo_point(pose, self.sensors[sensor], self.mount, distance_m)
        within = KNOWN_WITHIN_M + CONE_SPREAD * distance_m
        if self.known is not None and self.known.clearance(*point) <= within:
            return True
        return len(self._accounted) > 0 and float(np.min(np.hypot(*(self._accounted - point).T))) <= within

    def update(self, t: float, pose, sonar_sensor: int | None, sonar_m: float | None, new_reading: bool) -> None:
        """One sample (sonar_m in metres, None for no echo): an echo of what the route was planned
        around is not news; the echoes found are reported, the client told where the robot is."""
        if (new_reading and sonar_sensor is not None and sonar_m is not None
                and self._is_known(pose, sonar_sensor, sonar_m)):
            new_reading = False
            self.known_echoes += 1
        events = len(self.planner.events)
        self.planner.update(t, pose, sonar_sensor, sonar_m, new_reading)
        if len(self.planner.events) > events and self.planner.events[-1].kind in ("detour", "widen", "chain"):
            self._check_detour(t, pose)
        if self.client is None:
            return
        hits = self.planner.hits
        if len(hits) > self._seen:
            near = [p for p in hits[self._seen:] if math.dist(p, (pose[0], pose[1])) <= self.report_range_m]
            self._seen = len(hits)
            if near:
                self.client.report_points(near, self.report_radius_m)
                self._sent.extend(near)
        here = (pose[0], pose[1])
        if self._waiting_since is not None:
            self._await_repair(t, pose)
        elif not self.planner.stopped or self._final:
            self.client.query(here, self.goal)
        elif self.repairs >= MAX_REPAIRS:
            self._final = True
            self.planner.stopped += f"; the route was repaired {MAX_REPAIRS} times already"
        elif not self.planner.sweeping(t):
            # Only after looking round: what it saw is reported before the repair is asked for.
            self._waiting_since, self._waiting_wall_s = t, time.monotonic()
            self._asked = self.client.replan(here, self.goal)
            self._asking_with = len(self._sent)

    def _check_detour(self, t: float, pose) -> None:
        """The sonar's detour knows only what the sonars saw: one that runs into what the map (or
        what was reported) holds is refused, and the stop asks for a repaired route instead."""
        obstacles = self._known_set
        if obstacles is None:
            return
        if len(self._accounted):
            circles = np.column_stack([self._accounted, np.full(len(self._accounted), REPORT_RADIUS_M)])
            obstacles = obstacles.with_circles(circles)
        points = np.array(self.planner.planned_path)
        clearance = obstacles.clearance(points)
        worst = int(np.argmin(clearance))
        if clearance[worst] < self.pass_m:
            x, y = points[worst]
            self.planner.stop(t, pose, f"detour would pass {clearance[worst]:.2f} m from a mapped obstacle, "
                                       f"at ({x:.2f}, {y:.2f})")

    def _await_repair(self, t: float, pose) -> None:
        plan = self.client.latest_plan()
        if plan is not None and plan.request_id >= self._asked:
            waiting_since, self._waiting_since, self._asked = self._waiting_since, None, None
            self._final = True   # unless the route below is taken
            if not plan.ok:
                self.planner.stopped = f"{self.planner.stopped}; no repaired route ({plan.reason})"
                return
            start = (pose[0], pose[1])
            waypoints = [start] + [p for p in plan.waypoints[1:] if math.dist(p, start) > 2 * STEP_M]
            if len(waypoints) < 2:
                self.planner.stopped = f"{self.planner.stopped}; the repaired route ends where the robot stands"
                return
            self._final = False
            self.repairs += 1
            self.repair_ms.append((t - waiting_since) * 1e3)
            self._accounted = np.array(self._sent[:self._asking_with]).reshape(-1, 2)
            self.planner.retrack(t, pose, route_path(waypoints), f"repaired route {plan.roadmap_version}")
        elif (t - self._waiting_since > self.repair_wait_s
              and time.monotonic() - self._waiting_wall_s > self.repair_wait_s):
            self._waiting_since, self._asked, self._final = None, None, True
            self.planner.stopped = f"{self.planner.stopped}; no repaired route within {self.repair_wait_s:g} s"
