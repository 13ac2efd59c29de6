"""Reflex obstacle avoidance as the paper does it: a forward sonar below the safety distance suspends
the track, the robot follows an elliptical detour around the obstacle and rejoins the track.

Made robust: the obstacle is estimated from the echo points, the side is chosen from the
obstacle's offset or, on the line, by the paper's comparison of sensor pairs (its sensors 1/2
and 3/6, generalised to the sensors 60 degrees either side of the direction of motion); the
detour's lateral axis clears the obstacle by the robot's radius plus a margin; several
obstacles follow one another; a detour that is itself blocked ends in a safe stop with a reason.
"""
from __future__ import annotations

import math

from host.control.base import RefPoint, wrap_angle
from host.planner.corridor import CorridorQueries
from host.planner.detour import Hold, prepare_shapes
from host.planner.detour_planning import AT_LIMIT_RATE, WIDEN_M, AvoidanceEvent, DetourPlanning
from host.planner.obstacles import Obstacle, echo_point
from host.planner.path_geometry import PathIndex
from host.planner.sonar_focus import SonarFocus
from host.planner.sweep import StationarySweep, weave
from host.planner.trajectory import from_path

FORWARD_HALF_ANGLE_RAD = math.radians(35)  # a sensor "looks along the motion" within this
SIDE_HALF_ANGLE_RAD = math.radians(75)  # and diagonally ahead within this
SETTLE_BEFORE_SWEEP_S = 0.5  # after a stop, stand still this long before turning to look round
LONGEST_PREPARED_DETOUR_M = 8.0  # detour shapes made before the run up to this length
JOIN_M = 0.15  # an echo this near an obstacle's disc (or its expected echo) is of that obstacle


class AvoidancePlanner(CorridorQueries, DetourPlanning):
    def __init__(self, robot, cfg, path_xy, cruise_m_s: float, accel_m_s2: float):
        self.robot, self.cruise, self.accel = robot, cruise_m_s, accel_m_s2
        self.safety = cfg["avoidance.safety_distance_m"]
        self.stop_distance = cfg["avoidance.stop_distance_m"]
        self.assumed_r = cfg["avoidance.assumed_radius_m"]
        self.margin = cfg["avoidance.margin_m"]
        self.rejoin = cfg["avoidance.rejoin_m"]
        self.max_offset = cfg["avoidance.max_offset_m"]
        self.r_robot = robot.body.radius_m
        self.sweep = (math.radians(cfg["avoidance.sweep_amplitude_deg"]), cfg["avoidance.sweep_period_s"])
        self.sensors = robot.sonar.angles_rad
        self._focus = SonarFocus(self.sensors) if cfg["avoidance.focus_sonars"] else None
        self._order: tuple[int, ...] | None = None
        self.mount = robot.sonar.mount_radius_m
        # The sweep at rest (sweep.py): every sensor pings at each 15-degree step.
        self._stationary = (math.radians(cfg["avoidance.stationary_sweep_step_deg"]),
                            int(cfg["avoidance.stationary_sweep_steps"]),
                            len(self.sensors) * robot.sonar.spacing_s, robot.limits.max_yaw_rate_rad_s)
        self.sweep_after_stop = cfg["avoidance.sweep_after_stop"]
        self._ping_cycle_m = cruise_m_s * len(self.sensors) * robot.sonar.spacing_s  # travel between two pings of a sensor
        self.track = PathIndex(list(path_xy))
        # A detour spans an obstacle and its approach and rejoin, a chain of them a few: no more
        # than the track, and rarely more than a few metres.
        prepare_shapes(min(self.track.length_m, LONGEST_PREPARED_DETOUR_M))
        track = from_path("track", self.track.points, cruise_m_s, accel_m_s2)
        self._weave_t0 = 0.0
        self._after_sweep = None
        self._motion_at_rest: float | None = None
        if cfg["avoidance.sweep_at_start"]:
            start = self.track.points[0]
            self._set_reference(StationarySweep(start, 0.0, *self._stationary), 0.0, PathIndex(self.track.points))
            self._after_sweep = track
            (x0, y0), (x1, y1) = self.track.points[0], self.track.point_at(0.05, 0.0)
            self._motion_at_rest = math.atan2(y1 - y0, x1 - x0)
            self.mode = "sweep"
        else:
            self._set_reference(track, 0.0, PathIndex(self.track.points))
            self.mode = "track"
        self.stopped: str | None = None
        self.clock_rate = 1.0  # the reference clock's rate (session.py): below 1, the wheels are at their limit
        self.wheels_limited = False  # whether they have been, once, in this run
        self.obstacles: list[Obstacle] = []
        self.events: list[AvoidanceEvent] = []
        self.latest: dict[int, float | None] = {}
        self.hits: list[tuple[float, float]] = []
        self._detour_end_s = 0.0
        self._avoiding: Obstacle | None = None
        self._side = 0
        self._planned_need = 0.0
        self._ends_beside: str | None = None  # the detour under way cannot rejoin before the end: why
        self._planned_for: list[Obstacle] = []   # every obstacle a detour was planned around
        self._offsets: list[tuple[float, float]] = []   # the detour in the track's frame: (s, offset towards _side)
        self._pending = None                             # a detour planned, its speed profile not yet made
        self.planned_path: list[tuple[float, float]] = []  # the latest detour's points

    # ---- the reference the controller follows -------------------------------------------
    def _set_reference(self, trajectory, t0: float, index: PathIndex) -> None:
        self.trajectory, self.t0, self.current = trajectory, t0, index

    def reference(self, t: float) -> RefPoint:
        ref = self.trajectory(t - self.t0)
        if self.stopped or self.mode == "sweep" or not self.sweep[0]:
            return ref
        offset, rate = weave(t - self._weave_t0, *self.sweep)
        return RefPoint(ref.x_m, ref.y_m, ref.heading_rad + offset, ref.vx_m_s, ref.vy_m_s, ref.wz_rad_s + rate)

    @property
    def end_s(self) -> float:
        return self.t0 + self.trajectory.duration_s

    # ---- one sample ----------------------------------------------------------------------
    def sweeping(self, t: float) -> bool:
        """Whether the robot is turning in place to look all round (at the start, after a stop)."""
        return isinstance(self.trajectory, StationarySweep) and t < self.t0 + self.trajectory.duration_s

    def update(self, t: float, pose, sonar_sensor: int | None, sonar_cm: int | None, new_reading: bool) -> None:
        self.wheels_limited = self.wheels_limited or self.clock_rate < AT_LIMIT_RATE
        if self._pending is not None:
            self._finish_plan(t)
        if self.mode == "sweep" and not self.sweeping(t):
            self._set_reference(self._after_sweep, t, PathIndex(self.track.points))
            self._weave_t0, self.mode, self._motion_at_rest = t, "track", None
            self.events.append(AvoidanceEvent(t, "swept", dict(obstacles=len(self.obstacles))))
        if self.stopped and not self.sweeping(t):
            return
        # The track's windowed searches (detour planning) look near the last answer: kept with
        # the robot, or on a dense track the first detour would start where the search began.
        self.track.progress(pose)
        if self.mode == "detour" and self.current.progress(pose) >= self._detour_end_s:
            if self._ends_beside:
                self._stop(t, pose, self._ends_beside)
                return
            self.mode = "track"
            self.events.append(AvoidanceEvent(t, "rejoined", dict(x_m=pose[0], y_m=pose[1])))
            if self._plan_for_known(t, pose):
                return
        if not new_reading or sonar_sensor is None:
            return
        if self.mode == "detour" and self._next_obstacle(t, pose):
            return
        distance = None if sonar_cm is None else sonar_cm / 100.0
        self.latest[sonar_sensor] = distance
        checked = distance is not None and self._take_echo(t, pose, sonar_sensor, distance)
        if self.mode == "track" and not checked:
            # The echo, if any, had the first say; an obstacle known from before that is a ping
            # cycle inside the safety distance without one (between the cones by then, or behind
            # the weave's look) is avoided all the same.
            self._plan_for_known(t, pose, self._ping_cycle_m)

    def sonar_order(self, t: float, pose) -> tuple[int, ...] | None:
        """The sensors the MCU should ping in turn now (sonar_focus.py); None: leave it as it is."""
        if self._focus is None:
            return None
        if self.mode not in ("track", "detour") or self.stopped:
            self._order = self._focus.order(pose[2], None)
            return self._order
        motion = self._motion(t)
        # A reference at its first instant stands still (a detour just installed): the order
        # the robot drives with stays, or it would flicker to all six for one cycle.
        if motion is not None or self._order is None:
            self._order = self._focus.order(pose[2], motion)
        return self._order

    def _take_echo(self, t: float, pose, sonar_sensor: int, distance: float) -> bool:
        """An echo ahead joins an obstacle; on a detour it may widen or block it, on the track
        stop the robot or start a detour. True if it looked for a known obstacle to avoid."""
        motion = self._motion(t)
        if motion is None:
            return False
        bearing = wrap_angle(pose[2] + self.sensors[sonar_sensor] - motion)
        point, origin = echo_point(pose, self.sensors[sonar_sensor], self.mount, distance)
        self.hits.append(point)
        if abs(bearing) > SIDE_HALF_ANGLE_RAD:
            return False
        # Every echo ahead or diagonally ahead joins an obstacle, at any range: an obstacle beside
        # the line is seen from afar by the forward cone, then lost in the blind sector between
        # the cones as the robot comes closer. What matters is whether its disc reaches into the
        # corridor the robot's disc sweeps, within the safety distance.
        s_robot = self.current.progress(pose)
        s_hit, lateral = self.current.locate(point)
        if s_hit < s_robot or abs(lateral) > self.r_robot + self.margin + 2 * self.assumed_r:
            return False
        # A far echo lies anywhere across its cone: one that no fitted disc lies near may still
        # be what a known obstacle would echo from there, and it joins that one rather than
        # stand for an obstacle of its own.
        obstacle = next((o for o in self.obstacles if o.near(point, JOIN_M)), None)
        if obstacle is None:
            obstacle = next((o for o in self.obstacles if o.explains(point, origin, JOIN_M)), None)
        if obstacle is None:
            obstacle = Obstacle(assumed_radius_m=self.assumed_r)
            self.obstacles.append(obstacle)
        obstacle.add(point, origin)
        if self.mode in ("sweep", "stopped"):
            return False  # looking only: what it finds is acted on when the robot moves on
        forward = abs(bearing) <= FORWARD_HALF_ANGLE_RAD
        if self.mode == "detour":
            if forward and distance < self.stop_distance:
                self._stop(t, pose, f"detour blocked: echo at {distance:.2f} m ahead, "
                                    f"at ({point[0]:.2f}, {point[1]:.2f})")
            elif obstacle is self._avoiding and self._need(obstacle, self._side) > self._planned_need + WIDEN_M:
                self._plan_detour(t, pose, obstacle, motion, keep_side=True)   # wider
            elif obstacle is self._avoiding and self._beside(lateral, s_hit, s_robot):
                # An echo of the obstacle being passed, too close beside the detour: wider by what it lacks.
                short = self.r_robot + self.margin / 2 - abs(lateral)
                self._plan_detour(t, pose, obstacle, motion, keep_side=True, at_least_m=self._planned_need + short + WIDEN_M)
            elif self._beside(lateral, s_hit, s_robot):
                # Something on the detour itself (a wall that goes on beyond the obstacle's disc):
                # stop while there is room, rather than wait for it to come dead ahead. What lies
                # on the track beyond the detour's end is for the next detour, after the rejoin.
                self._stop(t, pose, f"detour blocked: echo {lateral:+.2f} m beside it, "
                                    f"{s_hit - s_robot:.2f} m along, at ({point[0]:.2f}, {point[1]:.2f})")
            return False
        if forward and distance < self.stop_distance:
            self._stop(t, pose, f"obstacle {distance:.2f} m ahead, too close to pass: "
                                f"at ({point[0]:.2f}, {point[1]:.2f})")
            return False
        self._plan_for_known(t, pose)
        return True

    def _plan_for_known(self, t: float, pose, inside_m: float = 0.0) -> bool:
        """On the track: the nearest known obstacle that reaches the corridor within the safety
        distance (less inside_m) is avoided. True if a detour (or a stop) was planned."""
        blocking = self._blocking(self.current.progress(pose), inside_m)
        motion = self._motion(t)
        if blocking is None or motion is None:
            return False
        self._plan_detour(t, pose, blocking, motion)
        return self.mode != "track"

    def _motion(self, t: float) -> float | None:
        """The direction of motion: the reference's, or at rest the way it is about to go (or was going)."""
        ref = self.reference(t)
        if math.hypot(ref.vx_m_s, ref.vy_m_s) > 0.02:
            return math.atan2(ref.vy_m_s, ref.vx_m_s)
        return self._motion_at_rest

    def retrack(self, t: float, pose, path_xy, why: str) -> None:
        """A new track from where the robot stands (a repaired route): the stop is lifted and the
        obstacles seen so far are left to the route, which was planned around them."""
        self.track = PathIndex(list(path_xy))
        self._pending = None
        self._set_reference(from_path("track", self.track.points, self.cruise, self.accel), t,
                            PathIndex(self.track.points))
        self.mode, self.stopped, self.obstacles, self._avoiding, self._planned_for = "track", None, [], None, []
        self.events.append(AvoidanceEvent(t, "retrack", dict(why=why, x_m=pose[0], y_m=pose[1],
                                                             length_m=round(self.track.length_m, 3))))

    def stop(self, t: float, pose, reason: str) -> None:
        """A safe stop ordered from outside (a detour the map says cannot pass)."""
        if not self.stopped:
            self._stop(t, pose, reason)

    def _stop(self, t: float, pose, reason: str) -> None:
        self._pending = None
        here = (pose[0], pose[1])
        ref = self.reference(t)
        if math.hypot(ref.vx_m_s, ref.vy_m_s) > 0.02:
            self._motion_at_rest = math.atan2(ref.vy_m_s, ref.vx_m_s)
        # A round robot turning in place sweeps no new ground: looking all round is safe here.
        hold = Hold(here, pose[2])
        if self.sweep_after_stop:
            hold = StationarySweep(here, pose[2], *self._stationary, settle_s=SETTLE_BEFORE_SWEEP_S)
        self._set_reference(hold, t, PathIndex([here, (here[0] + 1e-3, here[1])]))
        self.stopped = reason
        self.mode = "stopped"
        self.events.append(AvoidanceEvent(t, "stop", dict(reason=reason, x_m=pose[0], y_m=pose[1])))

    _heading = 0.0
