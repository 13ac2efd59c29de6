"""Sonar obstacle avoidance on a track: the AvoidancePlanner, from echoes to detours, re-plans and safe stops.

Reflex avoidance as the paper does it: a forward sonar below the safety distance suspends the
track, the robot follows an elliptical detour around the obstacle and rejoins the track.

Made robust: the obstacle is estimated from the echo points, the side is chosen from the
obstacle's offset or, on the line, by the paper's comparison of sensor pairs (its sensors 1/2
and 3/6, generalised to the sensors 60 degrees either side of the direction of motion); the
detour's lateral axis clears the obstacle by the robot's radius plus a margin; several
obstacles follow one another; a detour that is itself blocked ends in a safe stop with a reason.
The detour's shape is detour.py's, the weave sweep.py's, the ping order sonar_focus.py's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from host.control.base import RefPoint, wrap_angle
from host.planner.detour import STEP_M, Hold, detour_lateral, prepare_shapes
from host.planner.fold import closest, unfolded
from host.planner.obstacles import CONE_HALF_TAN, Obstacle, echo_point
from host.planner.path_geometry import PathIndex
from host.planner.room import Walls
from host.planner.sonar_focus import SonarFocus
from host.planner.sweep import StationarySweep, weave
from host.planner.trajectory import from_path

FORWARD_HALF_ANGLE_RAD = math.radians(35)  # a sensor "looks along the motion" within this
SIDE_HALF_ANGLE_RAD = math.radians(75)  # and diagonally ahead within this
SETTLE_BEFORE_SWEEP_S = 0.5  # after a stop, stand still this long before turning to look round
LONGEST_PREPARED_DETOUR_M = 8.0  # detour shapes made before the run up to this length
JOIN_M = 0.15  # an echo this near an obstacle's disc (or its expected echo) is of that obstacle
WIDEN_M = 0.02  # a detour is re-planned wider when its obstacle turns out to need this much more
ENDS_BESIDE_M = 0.03  # a detour that ends further than this off the track's end does not rejoin it
# The robot's centre stays out of the obstacle's estimated disc grown by its radius and this part of
# the margin (the abeam offset keeps all of it, and the estimates' uncertainty): the whole margin
# lengthens the paper's detours past its 11 s (11.05-11.08 s in two of six nominal runs).
KEEP_OUT_MARGIN_FRACTION = 0.25
# A robot whose wheels have once been at their limit in the run (the reference's clock slowed:
# a weak motor) keeps this part instead. It lags its reference and has no headroom to catch up
# sideways, so it comes down behind an obstacle closer than planned; it cannot keep the track's
# time anyway. On the paper's track the nominal robot never reaches its limit.
LIMITED_KEEP_OUT_MARGIN_FRACTION = 0.5
# Below this rate the reference's clock is slowed by the wheels (governor.py): they have no
# headroom to catch up with a reference that steps sideways.
AT_LIMIT_RATE = 0.98
# Where on the path an echo or an obstacle lies is searched near the robot's progress, not over
# the whole path: a closed track passes its start again at its end, a figure eight its crossing.
LOOK_BACK_M = 1.0  # behind the robot (the obstacle being passed, abeam or just behind)
ECHO_AHEAD_M = 3.5  # ahead, for echoes (the sonars range 3 m)
OBSTACLE_AHEAD_M = 1.0  # ahead of the safety distance, for obstacles
# On the inside of a curve an offset beyond the radius of curvature folds the track's frame (the
# offset path runs backwards: a chord across the curve): a detour keeps within this part of it.
FOLD_FRACTION = 0.7
STRAIGHT_CURVATURE = 1e-6  # 1/m: a track nowhere more curved than this is straight
FOLD_SPAN_M = np.array([-0.4, -0.2, 0.0, 0.2, 0.4])  # where round the obstacle a detour is near its widest
NEAR_M = 0.3  # a point beside the track is placed on it within this of where the path followed says
START_M = 0.05  # the robot is at the start of the track until this far along it
SIDESTEP_SPEED_M_S = 0.2  # slower than this, an obstacle close ahead is stepped round sideways, not a stop
# The side rule (sensor pairs) counts free space only as far as a detour of this offset reaches:
# beyond it either side would do, and walls 1.5 m aside must not pick the side.
SIDE_RULE_OFFSET_M = 0.8
# A planned point never lies further beside the track than avoidance.max_offset_m and this (the
# keep-out circle may lift the shape a little past its offset abeam): beyond, a safe stop.
BEYOND_OFFSET_M = 0.4
# Where the room beside the obstacle is short of its whole margin, a detour still passes keeping
# this much less than the margin at it (half of avoidance.margin_m: the room keeps the other half
# from the mapped wall that bounds it).
SQUEEZE_M = 0.05
ROOM_WALLS = "room's walls"  # what bounds a detour's room when a known wall does
SIDE_LOOK_SIN = math.sin(math.radians(30))  # a sensor looks to a side when its ray leans this much towards it


@dataclass
class AvoidanceEvent:
    t_s: float
    kind: str  # "detour", "widen", "chain", "rejoined", "stop", "look" (at the start), "swept", "retrack"
    detail: dict = field(default_factory=dict)


class AvoidancePlanner:
    """Sonar avoidance on a track; implements the Planner protocol (host/planner/interface.py):
    clock_rate, events, hits, obstacles, stopped, mode, end_s, reference(), update(), sonar_order().
    Beyond it, for CloudRoute (host/cloud): sweeping(), stop() from outside, retrack() onto a
    repaired route, margin and planned_path.

    It owns, for one run: the settings ([avoidance] and the robot's body and sonar ring); the
    track and the reference followed now (trajectory, t0 and its path `current`: the track, a
    detour or a hold); the mode (sweep, track, detour, stopped) and the stop's reason; what the
    sonars told it (latest reading per sensor, every echo point, the obstacles they were merged
    into); and the detour under way (the obstacle avoided, its side, the offset planned, every
    obstacle planned for, its shape in the track's frame, where it ends, a plan whose speed
    profile is made in the next cycle).
    """

    def __init__(self, robot, cfg, path_xy, cruise_m_s: float, accel_m_s2: float, walls=None):
        """walls: the wall segments (x1, y1, x2, y2) of a known room, or None: a detour then
        keeps clear of them, and their echoes are theirs, not obstacles."""
        self.robot, self.cruise, self.accel = robot, cruise_m_s, accel_m_s2
        self.walls = Walls(walls) if walls is not None else None
        if self.walls is not None and self.walls.empty:
            self.walls = None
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
        for side in (1, -1):
            self.track.fold_limit(np.zeros(1), side, FOLD_FRACTION)  # the track's frame, made before the run
        self.track.frame_at(np.zeros(1))
        # On a straight track (s, n) is the plane: the detour's shape skips the frame's work.
        self._straight = self.track.sharpest_curvature_per_m < STRAIGHT_CURVATURE
        track = from_path("track", self.track.points, cruise_m_s, accel_m_s2)
        self._weave_t0 = 0.0
        self._after_sweep = None
        self._motion_at_rest: float | None = None
        (x0, y0), (x1, y1) = self.track.points[0], self.track.point_at(0.05, 0.0)
        self._start_direction = math.atan2(y1 - y0, x1 - x0)  # the way the robot is about to go
        self._start_swept = cfg["avoidance.sweep_at_start"]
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
        self._heading = 0.0  # the robot's heading when the side is chosen (_sensor_towards)
        self._s_track = 0.0  # the robot's progress along the track, kept every cycle
        self._pose = None  # the latest pose (the side sensors' echoes are placed from it)
        self._pose_at_start = None  # the first pose: whether the way ahead is seen from it
        self._room_asked = None  # the last _room answer, by what it was asked of
        # Where the track runs into a known wall (the robot's disc within half the margin of it),
        # and how far short of it a stop must be ordered: the braking from cruise, and the margin.
        self._wall_crossings = self.walls.crossings(self.track, self.r_robot + self.margin / 2) if self.walls else []
        self._wall_stop_ahead_m = cruise_m_s ** 2 / (2 * accel_m_s2) + self.margin

    # ---- the reference the controller follows -----------------------------------------
    def _set_reference(self, trajectory, t0: float, index: PathIndex, track_s=None, hold: bool = False) -> None:
        """track_s: the track's arc length at each point of the path followed (a detour's points lie
        beside the track: the robot's progress along the track is read from its progress along
        the detour, not from the nearest point of the track, which on a curve lies far ahead or
        behind); None: the path is the track. hold: a stop, where the progress stays."""
        self.trajectory, self.t0, self.current = trajectory, t0, index
        self._current_track_s = "hold" if hold else track_s

    def reference(self, t: float) -> RefPoint:
        ref = self.trajectory(t - self.t0)
        if self.stopped or self.mode == "sweep" or not self.sweep[0]:
            return ref
        offset, rate = weave(t - self._weave_t0, *self.sweep)
        return RefPoint(ref.x_m, ref.y_m, ref.heading_rad + offset, ref.vx_m_s, ref.vy_m_s, ref.wz_rad_s + rate)

    @property
    def end_s(self) -> float:
        return self.t0 + self.trajectory.duration_s

    # ---- one sample -------------------------------------------------------------------
    def sweeping(self, t: float) -> bool:
        """Whether the robot is turning in place to look all round (at the start, after a stop)."""
        return isinstance(self.trajectory, StationarySweep) and t < self.t0 + self.trajectory.duration_s

    def update(self, t: float, pose, sonar_sensor: int | None, sonar_m: float | None, new_reading: bool) -> None:
        """One sample: the pose and the latest sonar reading, its sensor and its distance in metres
        (None for no echo); new_reading: it arrived with this sample (it is given again until the next)."""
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
        self._s_track = self._track_s_at(self.current.progress(pose))
        self._pose = pose
        if self._pose_at_start is None:
            self._pose_at_start = pose
            if self.mode == "track" and self._start_unseen(pose) and self._look_first(t, pose):
                return
        if self.mode == "track" and self._stop_for_wall(t, pose):
            return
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
        self.latest[sonar_sensor] = sonar_m
        checked = sonar_m is not None and self._take_echo(t, pose, sonar_sensor, sonar_m)
        if self.mode == "track" and not checked:
            # The echo, if any, had the first say; an obstacle known from before that is a ping
            # cycle inside the safety distance without one (between the cones by then, or behind
            # the weave's look) is avoided all the same.
            self._plan_for_known(t, pose, self._ping_cycle_m)

    def _track_s_at(self, s_current: float) -> float:
        """The track's arc length at arc length s of the path followed now."""
        mapping = self._current_track_s
        if mapping is None:
            return s_current
        if isinstance(mapping, str):
            return self._s_track
        return float(np.interp(s_current, *mapping))

    def _near_on_track(self, xy, s_track: float) -> tuple[float, float]:
        """(s, n) of a point beside the track about s_track (read from the path followed): its
        nearest point of the track within NEAR_M of there, not of the whole track, which on a
        curve or where the track passes near itself may lie far ahead or behind."""
        return self.track.locate((xy[0], xy[1]), between=(s_track - NEAR_M, s_track + NEAR_M))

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
        if motion is None and self.mode == "track" and self._at_start():
            motion = self._start_direction  # standing at the start: what is ahead counts already
        if motion is None:
            return False
        bearing = wrap_angle(pose[2] + self.sensors[sonar_sensor] - motion)
        point, origin = echo_point(pose, self.sensors[sonar_sensor], self.mount, distance)
        self.hits.append(point)
        if abs(bearing) > SIDE_HALF_ANGLE_RAD or self._wall_echo(pose, sonar_sensor, distance, point, origin):
            return False  # behind, or a known wall's: the detour's room keeps clear of the walls
        # Every echo ahead or diagonally ahead joins an obstacle, at any range: an obstacle beside
        # the line is seen from afar by the forward cone, then lost in the blind sector between
        # the cones as the robot comes closer. What matters is whether its disc reaches into the
        # corridor the robot's disc sweeps, within the safety distance.
        s_robot = self.current.progress(pose)
        s_hit, lateral = self.current.locate(point, between=(s_robot - LOOK_BACK_M, s_robot + ECHO_AHEAD_M))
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
            if forward and distance < self.stop_distance and abs(lateral) < self.r_robot + self.margin / 2:
                # Close ahead and on the detour's own corridor (one that turns away from it, round
                # the obstacle it is passing, is not blocked by it).
                self._stop(t, pose, f"detour blocked: echo at {distance:.2f} m ahead, "
                                    f"at ({point[0]:.2f}, {point[1]:.2f})")
            elif obstacle is self._avoiding and self._need(obstacle, self._side) > self._planned_need + WIDEN_M:
                self._plan_detour(t, pose, obstacle, motion, keep_side=True)   # wider
            elif obstacle is self._avoiding and self._beside(lateral, s_hit, s_robot):
                # An echo of the obstacle being passed, too close beside the detour: wider by what it lacks.
                short = self.r_robot + self.margin / 2 - abs(lateral)
                self._plan_detour(t, pose, obstacle, motion, keep_side=True, at_least_m=self._planned_need + short + WIDEN_M)
            elif self._beside(lateral, s_hit, s_robot) and obstacle is not self._avoiding \
                    and not any(obstacle is p for p in self._planned_for) and self._other_on_detour(t, pose, obstacle, motion):
                pass
            elif self._beside(lateral, s_hit, s_robot):
                # Something on the detour itself (a wall that goes on beyond the obstacle's disc):
                # stop while there is room, rather than wait for it to come dead ahead. What lies
                # on the track beyond the detour's end is for the next detour, after the rejoin.
                self._stop(t, pose, f"detour blocked: echo {lateral:+.2f} m beside it, "
                                    f"{s_hit - s_robot:.2f} m along, at ({point[0]:.2f}, {point[1]:.2f})")
            return False
        if forward and distance < self.stop_distance:
            ref = self.reference(t)
            if math.hypot(ref.vx_m_s, ref.vy_m_s) <= SIDESTEP_SPEED_M_S and \
                    self._ahead_in_corridor(obstacle, s_robot, -self.safety) is not None:
                # Slow (just off the start, or just started again): an omnidirectional robot can
                # step sideways round it, the detour's keep-out holding it clear of the disc.
                if not self._look_first(t, pose):
                    self._plan_detour(t, pose, obstacle, motion)
                return True
            self._stop(t, pose, f"obstacle {distance:.2f} m ahead, too close to pass: "
                                f"at ({point[0]:.2f}, {point[1]:.2f})")
            return False
        self._plan_for_known(t, pose)
        return True

    def _stop_for_wall(self, t: float, pose) -> bool:
        """A safe stop short of where the track runs into a known wall (its echoes are the wall's,
        not an obstacle's, and no detour can go round it). True if stopped."""
        for s_wall, (x, y) in self._wall_crossings:
            if self._s_track <= s_wall:
                if self._s_track >= s_wall - self._wall_stop_ahead_m:
                    self._stop(t, pose, f"the track runs into a mapped wall at ({x:.2f}, {y:.2f})")
                    return True
                return False
        return False

    def _wall_echo(self, pose, sensor: int, distance: float, point, origin) -> bool:
        """Whether a reading is a known wall's: near the wall, or the nearest wall across the cone."""
        if self.walls is None:
            return False
        return self.walls.near(point) or self.walls.echoed(origin, pose[2] + self.sensors[sensor], distance,
                                                           math.atan(CONE_HALF_TAN))

    def _other_on_detour(self, t: float, pose, obstacle: Obstacle, motion: float) -> bool:
        """Another obstacle echoing on the detour itself (two close together): passed on the
        detour's side, the detour is merged round it (or, wider than there is room for, a safe
        stop); on the other side, once the robot is abeam the one it is passing, a detour of its
        own starts from here. True if re-planned."""
        self._heading = pose[2]
        if self._choose_side(obstacle, motion) == self._side:
            self._plan_detour(t, pose, obstacle, motion, keep_side=True, merge=True)
            return True
        passing = self._avoiding
        if passing is None or self._s_track >= self._on_track((passing.x_m, passing.y_m))[0]:
            self._plan_detour(t, pose, obstacle, motion)
            return True
        return False

    def _plan_for_known(self, t: float, pose, inside_m: float = 0.0) -> bool:
        """On the track: the nearest known obstacle that reaches the corridor within the safety
        distance (less inside_m) is avoided. True if a detour (or a stop) was planned."""
        blocking = self._blocking(self.current.progress(pose), inside_m)
        motion = self._motion(t)
        if motion is None and blocking is not None and self._at_start():
            motion = self._start_direction
        if blocking is None or motion is None:
            return False
        if self._look_first(t, pose):
            return True
        self._plan_detour(t, pose, blocking, motion)
        return self.mode != "track"

    def _start_unseen(self, pose) -> bool:
        """Whether the way the track leaves the start lies between the sensors' cones, as the robot
        stands (the figure eight leaves at 45 degrees, between the sensors at 0 and 60): what is
        on the track just ahead may not echo until the robot is at it."""
        # More than a cone's width off every sensor's axis: within it the cone's edge still looks
        # along the way ahead (hand_drawn.csv leaves 5.6 degrees off a sensor's axis).
        cone = 2 * math.atan(CONE_HALF_TAN)
        return all(abs(wrap_angle(pose[2] + a - self._start_direction)) > cone for a in self.sensors)

    def _at_start(self) -> bool:
        """Whether the robot still stands at the track's start (or has barely left it)."""
        return self._s_track < START_M and self.current is not None and self._current_track_s is None

    def _look_first(self, t: float, pose) -> bool:
        """An obstacle within the safety distance while the robot stands at the start, or a start
        whose way ahead no sensor looks along: it looks round first, in the paper's 15-degree
        steps (every sensor pings at each), so an obstacle is seen and sized and the sides seen
        before it moves; then it goes round, sideways if need be. True if the look began."""
        if self._start_swept or not self._at_start():
            return False
        self._start_swept = True
        here = (pose[0], pose[1])
        self._set_reference(StationarySweep(here, pose[2], *self._stationary), t, PathIndex(self.track.points))
        self._after_sweep = from_path("track", self.track.points, self.cruise, self.accel)
        self._motion_at_rest = self._start_direction
        self.mode = "sweep"
        self.events.append(AvoidanceEvent(t, "look", dict(x_m=pose[0], y_m=pose[1], obstacles=len(self.obstacles))))
        return True

    def _motion(self, t: float) -> float | None:
        """The direction of motion: the reference's, or at rest the way it is about to go (or was going)."""
        ref = self.reference(t)
        if math.hypot(ref.vx_m_s, ref.vy_m_s) > 0.02:
            return math.atan2(ref.vy_m_s, ref.vx_m_s)
        return self._motion_at_rest

    # ---- the corridor: does an obstacle reach it, which side, how far out -------------
    def _reaches(self, o: Obstacle, s_robot: float) -> bool:
        """Whether the obstacle's disc reaches into the corridor of the path followed now, ahead."""
        return self._ahead_in_corridor(o, s_robot) is not None

    def _ahead_in_corridor(self, o: Obstacle, s_robot: float, inside_m: float = 0.0) -> float | None:
        """How far ahead the obstacle's near side is, if its disc, and one of its echoes, reach
        into the corridor of the path followed now within the safety distance (less inside_m)."""
        window = (s_robot - LOOK_BACK_M, s_robot + self.safety + self.mount + OBSTACLE_AHEAD_M)
        s_o, lat = self.current.locate((o.x_m, o.y_m), between=window)
        ahead = s_o - o.radius_m - s_robot
        if (abs(lat) < self.r_robot + self.margin + o.radius_m and 0.0 < ahead < self.safety + self.mount - inside_m
                and self._points_reach(o, window)):
            return ahead
        return None

    def _points_reach(self, o: Obstacle, window) -> bool:
        """Whether an echo of the obstacle may lie in the corridor the robot's disc sweeps along the
        path followed now, given where across its cone it came from. The disc fitted to a wall's
        echoes reaches far beyond the wall; its points tell a wall beside the path from an
        obstacle on it."""
        if not o.points:
            return False
        corridor = self.r_robot + self.margin / 2
        points, origins = np.asarray(o.points, dtype=float), np.asarray(o.origins, dtype=float)
        across = np.hypot(*(points - origins).T) * CONE_HALF_TAN
        return bool(np.any(self.current.distances(points, window) - across < corridor))

    def _blocking(self, s_robot: float, inside_m: float = 0.0):
        """The nearest known obstacle that reaches into the robot's corridor within the safety
        distance (less inside_m) ahead, or None."""
        best = None
        for o in self.obstacles:
            ahead = self._ahead_in_corridor(o, s_robot, inside_m)
            if ahead is not None and (best is None or ahead < best[0]):
                best = (ahead, o)
        return None if best is None else best[1]

    def _beside(self, lateral: float, s_hit: float, s_robot: float) -> bool:
        """An echo on the detour itself, ahead within the safety distance and before its end."""
        return (abs(lateral) < self.r_robot + self.margin / 2 and s_hit - s_robot < self.safety + self.mount
                and s_hit < self._detour_end_s)

    def _choose_side(self, obstacle: Obstacle, motion: float) -> int:
        """+1 to pass on the left of the direction of motion, -1 on the right: away from the
        obstacle's offset, or for one on the line the paper's sensor pairs."""
        _, lateral = self._on_track((obstacle.x_m, obstacle.y_m))
        if abs(lateral) > max(0.03, obstacle.uncertainty_m / 2):
            side = -1 if lateral > 0 else 1
        else:
            left = self.latest.get(self._sensor_towards(motion + math.radians(60)))
            right = self.latest.get(self._sensor_towards(motion - math.radians(60)))
            # Free beyond the widest detour's reach along the pair's rays is free enough: a wall
            # 1.5 m aside must not pick the side when either would do.
            reach = (SIDE_RULE_OFFSET_M + self.r_robot + self.margin) / math.sin(math.radians(60)) - self.mount
            left = reach if left is None else min(left, reach)
            right = reach if right is None else min(right, reach)
            side = 1 if left >= right else -1
        # On the inside of a sharp curve the detour cannot reach out as far as it needs before the
        # track's frame folds: the outside, if it has the room.
        s_obs, _ = self._on_track((obstacle.x_m, obstacle.y_m))
        if self._need(obstacle, side) > self._room(obstacle, side, s_obs)[0] and \
                self._need(obstacle, -side) <= self._room(obstacle, -side, s_obs)[0]:
            return -side  # no room on that side (a wall, an echo beside the track), room on the other
        if self._fold_room(s_obs, side) < self._need(obstacle, side):
            if self._fold_room(s_obs, -side) >= self._need(obstacle, -side) or \
                    self._fold_room(s_obs, -side) > self._fold_room(s_obs, side):
                side = -side
        return side

    def _room(self, obstacle: Obstacle, side: int, s_obs: float) -> tuple[float, str]:
        """How far beside the track towards `side`, round the obstacle, a detour may reach, and
        what bounds it: the walls of a known room, the latest echo of each sensor looking to that
        side (but the obstacle's own), else avoidance.max_offset_m. An omnidirectional robot
        needs no more room than its disc and the margin."""
        key = (id(obstacle), side, s_obs, self._pose)
        if self._room_asked is not None and self._room_asked[0] == key:
            return self._room_asked[1]  # asked again in the same cycle (the side's choice, then the plan)
        room, bound = self.max_offset, f"avoidance.max_offset_m = {self.max_offset:g} m"
        clear = self.r_robot + self.margin / 2
        s = s_obs + FOLD_SPAN_M
        px, py, nx, ny = self.track.frame_at(s)
        if self.walls is not None:
            wall = float(np.min(self.walls.along(px, py, side * nx, side * ny))) - clear
            if wall < room:
                room, bound = wall, ROOM_WALLS
        pose = self._pose
        if pose is not None:
            for sensor, reading in self.latest.items():
                if reading is None:
                    continue
                angle = pose[2] + self.sensors[sensor]
                if side * (math.cos(angle) * nx[2] + math.sin(angle) * ny[2]) < SIDE_LOOK_SIN:
                    continue
                point, origin = echo_point(pose, self.sensors[sensor], self.mount, reading)
                if obstacle.near(point, JOIN_M) or self._wall_echo(pose, sensor, reading, point, origin):
                    continue  # the obstacle's own, or a known wall's (the walls bound the room above)
                # Placed in the track's frame abeam the obstacle (along its normal and its tangent).
                wx, wy = point[0] - px[2], point[1] - py[2]
                n_p, along = wx * nx[2] + wy * ny[2], wx * ny[2] - wy * nx[2]
                if side * n_p > 0 and abs(along) < self.safety + obstacle.radius_m and side * n_p - clear < room:
                    room, bound = side * n_p - clear, f"echo {abs(n_p):.2f} m beside the track"
        self._room_asked = (key, (room, bound))
        return room, bound

    def _fold_room(self, s_m: float, side: int) -> float:
        """How far towards `side` a detour may reach near s (where it is widest) before the track's
        frame folds."""
        return float(np.min(self.track.fold_limit(s_m + FOLD_SPAN_M, side, FOLD_FRACTION)))

    def _sensor_towards(self, world_angle: float) -> int:
        heading = self._heading
        return min(range(len(self.sensors)), key=lambda i: abs(wrap_angle(heading + self.sensors[i] - world_angle)))

    def _on_track(self, point):
        """(s, n) of a point on the track, near the robot's progress along it."""
        return self.track.locate(point, between=(self._s_track - LOOK_BACK_M,
                                                 self._s_track + self.safety + self.mount + OBSTACLE_AHEAD_M))

    def _need(self, obstacle: Obstacle, side: int) -> float:
        _, lat_obs = self._on_track((obstacle.x_m, obstacle.y_m))
        return side * lat_obs + obstacle.radius_m + self.r_robot + self.margin + min(obstacle.uncertainty_m, 0.15)

    # ---- detours: the next obstacle on one, planning one, its speed profile -----------
    def _next_obstacle(self, t: float, pose) -> bool:
        """On a detour, at each reading: a known obstacle other than the one being passed that
        reaches into the detour's corridor is dealt with now, whether or not it echoes again.
        With room to start a detour after the rejoin, it waits for the rejoin; without, on the
        same side it joins the detour under way, on the other a detour of its own starts from
        here, or, too close to the one being passed to go between them, the detour under way
        widens to pass it on its side too. True if re-planned."""
        s_robot = self.current.progress(pose)
        for o in self.obstacles:
            if any(o is p for p in self._planned_for) or not self._reaches(o, s_robot):
                continue
            ref = self.reference(t)
            motion = math.atan2(ref.vy_m_s, ref.vx_m_s)
            self._heading = pose[2]
            # Room to rejoin before it: the rejoin plans its own detour (merged, the robot would
            # stay off the track between the two), however few its echoes (a single far echo,
            # up to 0.2 m aside in its cone, once had a detour merged around where the obstacle
            # was not: disturbed random worlds 90 and 160 then passed the real one too close).
            s_near = self._on_track((o.x_m, o.y_m))[0] - o.radius_m
            room = s_near - self._offsets[-1][0] >= self.r_robot + self.stop_distance
            if self._choose_side(o, motion) == self._side:
                if room:
                    continue
                self._plan_detour(t, pose, o, motion, keep_side=True, merge=True)
                return True
            passing = self._avoiding
            # Too close to the one being passed for the robot to go between: no slalom, which
            # would cross it. Where the two discs overlap it is most often the same obstacle, its
            # far echoes taken for another: left alone. Otherwise the detour under way is widened
            # to pass this one on its side too (waiting for room to slalom, random world 180
            # under the disturbances drove into the second obstacle).
            apart = (math.inf if passing is None else
                     math.dist((o.x_m, o.y_m), (passing.x_m, passing.y_m)) - o.radius_m - passing.radius_m)
            if apart < 2 * (self.r_robot + self.margin):
                if apart <= 0.0 or room or len(o.points) < 2:
                    continue
                self._plan_detour(t, pose, o, motion, keep_side=True, merge=True)
                return True
            # The other side: a slalom, once the robot is abeam the obstacle it is passing.
            s_here = self._s_track
            if len(o.points) < 2 or (passing is not None
                                     and s_here < self._on_track((passing.x_m, passing.y_m))[0]):
                continue
            if not room:
                self._plan_detour(t, pose, o, motion)
                return True
        return False

    def _plan_detour(self, t: float, pose, obstacle: Obstacle, motion: float, keep_side: bool = False,
                     merge: bool = False, at_least_m: float = 0.0, other_side: bool = False) -> None:
        """A detour around `obstacle` from where the robot is. keep_side: a widening (or, with
        merge, the next obstacle on the same side: the detour under way is kept where it is wider).
        at_least_m: the least offset beside the obstacle. other_side: the side chosen met a wall, the other is tried."""
        self._heading = pose[2]
        side = self._side if keep_side else self._choose_side(obstacle, motion)
        if other_side:
            side = -side
        track = self.track
        # From where the robot is, not where the reference is: a robot that lags (saturated wheels)
        # would otherwise cut the corner towards the obstacle.
        ref = self.reference(t)
        s_cur = self.current.progress(pose)
        s_ref_cur = self.current.locate((ref.x_m, ref.y_m), between=(s_cur - LOOK_BACK_M, s_cur + LOOK_BACK_M))[0]
        s_robot, n_robot = self._near_on_track(pose, self._s_track)
        s_ref, n_ref = self._near_on_track((ref.x_m, ref.y_m), self._track_s_at(s_ref_cur))
        s_start = min(s_robot, s_ref)
        s_obs, lat_obs = self._on_track((obstacle.x_m, obstacle.y_m))
        s_end = min(track.length_m, s_obs + obstacle.radius_m + self.rejoin)
        if s_end - s_start < 2 * STEP_M:
            self._stop(t, pose, "no room to detour before the end of the track")
            return
        need = self._need(obstacle, side)
        if need < WIDEN_M:
            return  # it clears the corridor after all (a wall beside the path)
        if keep_side and obstacle is self._avoiding:
            # An estimate that grew once tends to grow again as the robot closes in: widen by
            # as much again, so the robot is not always one re-plan behind.
            need = max(need + (need - self._planned_need), self._planned_need + WIDEN_M)
        need = max(need, at_least_m)
        room, bound = self._room(obstacle, side, s_obs)
        if need > room >= max(self._need(obstacle, side) - SQUEEZE_M, at_least_m) and bound == ROOM_WALLS:
            # Short of the whole margin, but with the half of it the 5 cm asks for at the
            # obstacle (and its estimate's uncertainty) and at the mapped wall that bounds the
            # room: passed as wide as there is room (room/nominal seeds 3, 14, 24, 39 stopped
            # 1-5 cm short of the whole margin, a way past open). An echo's place is known only
            # within its cone: the room it leaves keeps the whole margin.
            need = room
        if need > room:
            self._stop(t, pose, f"detour blocked: round the obstacle at ({obstacle.x_m:.2f}, {obstacle.y_m:.2f}) it "
                                f"would leave the track by {need:.3f} m, more than the {room:.3f} m that the "
                                f"{bound} allows")
            return
        n_here = side * n_robot
        keep_out = LIMITED_KEEP_OUT_MARGIN_FRACTION if self.wheels_limited else KEEP_OUT_MARGIN_FRACTION
        from_rest = self._at_start() and math.hypot(ref.vx_m_s, ref.vy_m_s) < SIDESTEP_SPEED_M_S
        if from_rest:
            keep_out = 1.0  # from standstill the margin costs no speed: the whole of it
        keep_clear = (s_obs, side * lat_obs, obstacle.radius_m + self.r_robot + self.margin * keep_out)
        passing = self._avoiding
        keep_below = None
        if passing is not None and passing is not obstacle and side != self._side and self.mode == "detour":
            # A slalom from beside the obstacle being passed: the path crosses over only beyond it.
            s_p, lat_p = self._on_track((passing.x_m, passing.y_m))
            # Its echoes stop the robot within half the margin (_beside): the path keeps outside that.
            keep_below = (s_p, side * lat_p, passing.radius_m + self.r_robot + self.margin / 2)
        offsets = detour_lateral(s_start, s_end, s_obs, need, s_obs - obstacle.radius_m - self.safety - self.mount,
                                 n_here, widening=keep_side, previous=self._offsets if merge else None,
                                 keep_clear=keep_clear, n_reference=side * n_ref,
                                 blend_jump=self.clock_rate < AT_LIMIT_RATE, s_end_max=track.length_m,
                                 keep_below=keep_below, frame=None if self._straight else self._frame(side),
                                 n_bounds=self._bounds(side), from_rest=from_rest)
        farthest = max(abs(n) for _, n in offsets)
        wall_gap = self._wall_gap(offsets, side)
        if wall_gap is not None:
            # Held off the walls everywhere but where the obstacle's keep-out lifts it past them:
            # a new detour may go round the other side, which has room abeam or stops saying why.
            if not keep_side and not other_side:
                self._plan_detour(t, pose, obstacle, motion, at_least_m=at_least_m, other_side=True)
                return
            self._stop(t, pose, f"detour blocked: round the obstacle at ({obstacle.x_m:.2f}, {obstacle.y_m:.2f}) "
                                f"it would pass {wall_gap:.2f} m from the {ROOM_WALLS}")
            return
        if not farthest <= self.max_offset + BEYOND_OFFSET_M:  # not finite either
            # A shape that runs out of the planner's reach is a fault of the plan, not a way past:
            # followed, it led the robot into the room's wall.
            self._stop(t, pose, f"detour round the obstacle at ({obstacle.x_m:.2f}, {obstacle.y_m:.2f}) "
                                f"planned {farthest:.2f} m beside the track, beyond the planner's reach "
                                f"of {self.max_offset + BEYOND_OFFSET_M:.2f} m")
            return
        # The bump peaks past its height abeam the obstacle where the obstacle is off its middle:
        # it is held within the room found beside the obstacle (the wall or echo that bounds it),
        # which is at least what the obstacle needs (a flat top: the robot moves sideways freely).
        # Not a merge: the detour under way keeps what the obstacle before needed.
        if not merge and max(n for _, n in offsets) > room:
            offsets = [(s, min(n, room)) for s, n in offsets]
        s_end = offsets[-1][0]
        self._offsets = offsets
        # Held up by the keep-out to the very end of the track: the detour cannot come back to
        # it, and the robot would end beside the end rather than at it.
        beside = offsets[-1][1]
        where = "the end of the track is" if s_end >= track.length_m - 1e-6 else \
            f"the track {s_end - s_obs:.2f} m past the obstacle is still"
        self._ends_beside = None if beside <= ENDS_BESIDE_M else (
            f"{where} within the keep-out of the obstacle at ({obstacle.x_m:.2f}, "
            f"{obstacle.y_m:.2f}): its detour ends {beside:.2f} m beside it")
        grid, lateral = np.array(offsets).T
        points = track.points_at(grid, side * lateral)
        kept = unfolded(points)
        if len(kept) < len(points):
            # Where the keep-out held it beyond the fold of a sharp curve, the path ran back on
            # itself: those points are left out (the grid keeps its arc lengths for the rest). If
            # what is left comes within the obstacle's keep-out, no detour fits the curve here.
            points = [points[k] for k in kept]
            grid = grid[kept]
            if closest(points[1:], (obstacle.x_m, obstacle.y_m)) < keep_clear[2] - WIDEN_M:
                self._stop(t, pose, f"detour blocked: round the obstacle at ({obstacle.x_m:.2f}, "
                                    f"{obstacle.y_m:.2f}) no detour on the {'left' if side > 0 else 'right'} "
                                    f"fits the track's curve")
                return
        # The rest of the track keeps its own points (a straight track needs few).
        beyond = [k for k, si in enumerate(track.s) if si > s_end + STEP_M]
        if not beyond and s_end < track.length_m - 1e-6:
            beyond = [len(track.points) - 1]  # a rejoin just short of the end: the track's end is still the goal
        detour = points + [track.points[k] for k in beyond]
        track_s = np.concatenate((grid, [track.s[k] for k in beyond]))
        # Its speed profile is made in the next cycle (_finish_plan): the two halves of the work
        # each fit well inside a cycle's budget; the robot keeps its reference 15 ms longer.
        self._pending, self.planned_path = (detour, len(points), track_s), detour
        self.mode = "detour"
        self._avoiding, self._side, self._planned_need = obstacle, side, need
        if not any(obstacle is p for p in self._planned_for):
            self._planned_for.append(obstacle)
        self.events.append(AvoidanceEvent(t, "chain" if merge else "widen" if keep_side else "detour", dict(
            obstacle=(round(obstacle.x_m, 3), round(obstacle.y_m, 3), round(obstacle.radius_m, 3)),
            side="left" if side > 0 else "right", lateral_offset_m=round(need, 3),
            along_axis_m=round((s_end - s_start) / 2, 3))))

    def _bounds(self, side: int):
        """s -> (least, largest) offset towards `side` a detour may take at each s: below the fold
        of the track's frame on the inside of a curve, and clear of a known room's walls along the
        normal there. The room abeam the obstacle (_room) bounds the detour's height; its approach
        and rejoin are bounded here: on the outside of a curve the normals fan out, and a detour
        as high as the room abeam allows met the wall before or after the obstacle (room/nominal
        seeds 51 and 57, 3-33 cm into it)."""
        track, walls = self.track, self.walls
        if self._straight and walls is None:
            return None
        clear = self.r_robot + self.margin / 2

        def bounds(s):
            if self._straight:
                low, high = np.full(len(s), -np.inf), np.full(len(s), np.inf)
            else:
                low, high = -track.fold_limit(s, -side, FOLD_FRACTION), track.fold_limit(s, side, FOLD_FRACTION)
            if walls is not None:
                high = np.minimum(high, walls.room_along(track, s, side, clear))
            return low, high
        return bounds

    def _wall_gap(self, offsets, side: int) -> float | None:
        """How near a known wall the robot's centre on the detour would pass, if nearer than its
        radius and a quarter of the margin (the keep-out circle may lift the shape past the
        bounds); None: clear of them."""
        if self.walls is None:
            return None
        grid, lateral = np.array(offsets).T
        return self.walls.closest_pass(self.track, grid, side * lateral, self.r_robot + self.margin / 4)

    def _frame(self, side: int):
        """The track's frame with its normal towards `side` (detour.py's frame)."""
        def frame(s):
            x, y, nx, ny = self.track.frame_at(s)
            return x, y, side * nx, side * ny
        frame.centres = {}  # the circles' centres in the plane, made once for the plan (detour._centre)
        return frame

    def _finish_plan(self, t: float) -> None:
        detour, n_points, track_s = self._pending
        self._pending = None
        ref = self.reference(t)
        trajectory = from_path("detour", detour, self.cruise, self.accel,
                               start_speed_m_s=math.hypot(ref.vx_m_s, ref.vy_m_s))
        index = PathIndex(detour)
        self._set_reference(trajectory, t, index, (np.asarray(index.s), track_s))
        self._detour_end_s = index.s[n_points - 1]  # where the detour's last point meets the track

    # ---- stops and new tracks ---------------------------------------------------------
    def retrack(self, t: float, pose, path_xy, why: str) -> None:
        """A new track from where the robot stands (a repaired route): the stop is lifted and the
        obstacles seen so far are left to the route, which was planned around them."""
        self.track = PathIndex(list(path_xy))
        self._pending = None
        self._set_reference(from_path("track", self.track.points, self.cruise, self.accel), t,
                            PathIndex(self.track.points))
        self.mode, self.stopped, self.obstacles, self._avoiding, self._planned_for = "track", None, [], None, []
        self._s_track = 0.0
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
        self._set_reference(hold, t, PathIndex([here, (here[0] + 1e-3, here[1])]), hold=True)
        self.stopped = reason
        self.mode = "stopped"
        self.events.append(AvoidanceEvent(t, "stop", dict(reason=reason, x_m=pose[0], y_m=pose[1])))
