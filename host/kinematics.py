"""Kiwi-drive kinematics: twist <-> wheel speeds, servo targets <-> wheel speeds, and odometry.

Model. Wheel i sits at angle a_i in the robot frame, at distance L from the centre, and drives
along the tangent (-sin a_i, cos a_i), perpendicular to its radius. Its surface speed for a
world-frame twist (xdot_w, ydot_w, phidot) at heading phi is

    V_i = R * dtheta_i = -sin(a_i + phi) * xdot_w + cos(a_i + phi) * ydot_w + L * phidot

so V = J(phi) @ (xdot_w, ydot_w, phidot) with rows [-sin(a_i + phi), cos(a_i + phi), L].
J(phi) = J(0) @ Rot(-phi), where Rot(-phi) turns a world twist into the body twist (vx, vy, wz);
the body-frame Jacobian J(0) has rows [-sin a_i, cos a_i, L]. With the paper's a = 30, 270, 150
degrees this is literally its equations (2)-(4) with theta = 30 degrees:
    V1 = -sin(30 + phi) xdot + cos(30 + phi) ydot + L phidot
    V2 =  cos(phi) xdot      + sin(phi) ydot      + L phidot
    V3 = -sin(30 - phi) xdot - cos(30 - phi) ydot + L phidot
Three wheels 120 degrees apart make J invertible (|det| = 3*sqrt(3)/2 * L); the inverse gives
the twist from measured wheel speeds (odometry) and is computed once per robot.

The paper's special cases, body frame (phi = 0), checked numerically in tests/test_kinematics.py:
    (5) pure y motion:        V1 = -V3, V2 = 0                  holds
    (7) any translation:      V1 + V2 + V3 = 0                  holds
    (8) pure rotation:        V1 = V2 = V3 = L * phidot         holds
    (6) pure x motion:        paper "V1 = V3 = -2 V2"           WRONG
        the model gives V1 = V3 = -xdot/2, V2 = xdot, i.e. V1 = V3 = -V2/2 (V2 = -2 V1),
        which is what the paper's own prose says ("M2 is in 2-fold speeds").

Servo targets (Mini SSC, 0-254, neutral 127): above neutral turns the motor counter-clockwise,
faster towards 254; below neutral clockwise, faster towards 0. A positive wheel speed is a
counter-clockwise target times the wheel's `wheels.direction` sign. Within `dead_zone_steps`
of neutral the wheel does not turn; beyond, speed grows linearly from 0 at the dead-zone edge
to the no-load surface speed at the end of the range. The span from neutral to either end is
one number (host/robot.py refuses a description whose neutral is not midway). There is one
servo-target formula, `Kinematics.targets_from_commands`: a command u in [-1, 1] (a fraction of
the span, dead zone included) is the target neutral + direction * u * span, rounded. Every
controller sends its commands through it, and `kiwi wheels` / `kiwi drive` too, through
`targets_from_wheel_speeds`, whose nominal motor map adds the dead zone back so the commanded
speed is reached, and sends neutral for a speed below half a step.

Odometry integrates cumulative encoder counts: count deltas (signed 16-bit differences, so the
firmware's wrap modulo 2**16 is harmless) -> wheel travel -> body displacement (inverse
Jacobian) -> world displacement, rotated by the heading at the middle of the step.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from host.robot import Robot

COUNT_WRAP = 1 << 16
HALF_COUNT_WRAP = 1 << 15


def _rotation(heading_rad: float) -> np.ndarray:
    """Turns a body-frame twist (vx, vy, wz) into the world frame; the inverse is its transpose."""
    if not math.isfinite(heading_rad):
        raise ValueError(f"heading: a finite angle expected, got {heading_rad!r}")
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _vector3(values, what: str) -> np.ndarray:
    vector = np.asarray(values, dtype=float)
    if vector.shape != (3,):
        raise ValueError(f"{what}: three values expected, got shape {vector.shape}")
    if not np.all(np.isfinite(vector)):
        raise ValueError(f"{what}: finite values expected, got {vector.tolist()}")
    return vector


def servo_span_steps(servo) -> int:
    """Steps from neutral to either end of the servo range: one span for both directions
    (host/robot.py requires it of a description; a Servo built by hand is checked here)."""
    if servo.ccw_span_steps != servo.cw_span_steps:
        raise ValueError(f"servo span must be the same both ways: {servo.cw_span_steps} steps below neutral "
                         f"{servo.neutral}, {servo.ccw_span_steps} above")
    return servo.ccw_span_steps


class Kinematics:
    """Forward and inverse kinematics and the servo map of one robot description."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.span_steps = servo_span_steps(robot.servo)
        self.angles_rad = np.array(robot.wheels.angles_rad)
        self.center_distance_m = robot.wheels.center_distance_m
        self.max_wheel_speed_m_s = robot.max_wheel_speed_m_s
        self.direction = np.array(robot.wheels.direction, dtype=float)
        self.body_jacobian = self._jacobian_at(0.0)
        self.body_jacobian_inverse = np.linalg.inv(self.body_jacobian)

    def _jacobian_at(self, heading_rad: float) -> np.ndarray:
        angles = self.angles_rad + heading_rad
        return np.column_stack([-np.sin(angles), np.cos(angles), np.full(3, self.center_distance_m)])

    def jacobian(self, heading_rad: float = 0.0) -> np.ndarray:
        """World-frame Jacobian: wheel speeds (m/s) = J @ (xdot_w m/s, ydot_w m/s, phidot rad/s)."""
        return self._jacobian_at(heading_rad)

    def wheel_speeds_from_body_twist(self, vx_m_s: float, vy_m_s: float, wz_rad_s: float) -> np.ndarray:
        return self.body_jacobian @ _vector3((vx_m_s, vy_m_s, wz_rad_s), "body twist")

    def wheel_speeds_from_world_twist(self, xdot_m_s: float, ydot_m_s: float, phidot_rad_s: float,
                                      heading_rad: float) -> np.ndarray:
        world = _vector3((xdot_m_s, ydot_m_s, phidot_rad_s), "world twist")
        return self.body_jacobian @ (_rotation(heading_rad).T @ world)

    def body_twist_from_wheel_speeds(self, wheel_speeds_m_s) -> np.ndarray:
        """(vx m/s, vy m/s, wz rad/s) in the robot frame."""
        return self.body_jacobian_inverse @ _vector3(wheel_speeds_m_s, "wheel speeds")

    def world_twist_from_wheel_speeds(self, wheel_speeds_m_s, heading_rad: float) -> np.ndarray:
        """(xdot m/s, ydot m/s, phidot rad/s) in the world frame."""
        return _rotation(heading_rad) @ self.body_twist_from_wheel_speeds(wheel_speeds_m_s)

    def saturate(self, wheel_speeds_m_s, limit_m_s: float | None = None) -> tuple[np.ndarray, float]:
        """Scale all wheels by one factor <= 1 so none exceeds the limit; the twist keeps its direction.

        Clipping wheels one by one would change the twist's direction, so the robot would leave
        its path; one common factor only slows it down. Returns (scaled speeds, factor).
        """
        speeds = _vector3(wheel_speeds_m_s, "wheel speeds")
        limit = self.max_wheel_speed_m_s if limit_m_s is None else float(limit_m_s)
        if not limit > 0.0:
            raise ValueError(f"saturation limit must be positive, got {limit_m_s!r}")
        peak = float(np.max(np.abs(speeds)))
        factor = 1.0 if peak <= limit else limit / peak
        return speeds * factor, factor

    def _dead_zone(self, dead_zone_steps: float | None) -> float:
        zone = self.robot.motor.dead_zone_steps if dead_zone_steps is None else float(dead_zone_steps)
        if not 0.0 <= zone < self.span_steps:
            raise ValueError(f"dead zone of {dead_zone_steps!r} steps is outside the servo range")
        return zone

    def targets_from_commands(self, commands) -> tuple[int, int, int]:
        """The one servo-target formula: three commands u in [-1, 1], fractions of the span beyond
        neutral with the dead zone included (u = 1 full speed in the wheel's positive direction),
        give the targets neutral + direction * u * span, rounded to the nearest step (half to
        even), within min_target..max_target. Every controller (host/control) and `kiwi wheels` /
        `kiwi drive` (through targets_from_wheel_speeds) send their targets through it."""
        servo = self.robot.servo
        span, neutral, low, high = self.span_steps, servo.neutral, servo.min_target, servo.max_target
        out = []
        for u, d in zip(commands, self.robot.wheels.direction):
            u = max(-1.0, min(1.0, u)) * d
            out.append(int(max(low, min(high, round(neutral + u * span)))))
        return tuple(out)

    def commands_from_targets(self, targets) -> tuple[float, float, float]:
        """The inverse of targets_from_commands (to the step): the command each target stands for."""
        neutral, span = self.robot.servo.neutral, self.span_steps
        return tuple((t - neutral) * d / span for t, d in zip(targets, self.robot.wheels.direction))

    def commands_from_wheel_speeds(self, wheel_speeds_m_s, dead_zone_steps: float | None = None) -> list[float]:
        """The nominal motor map's commands (fractions of the span, dead zone added back) that
        make the wheels turn at these speeds (m/s); 0 for a speed below half a step beyond the
        dead zone. Speeds beyond the no-load speed give more than 1 (full speed, once sent)."""
        zone = self._dead_zone(dead_zone_steps)
        span, v_max = self.span_steps, self.max_wheel_speed_m_s
        commands = []
        for speed in _vector3(wheel_speeds_m_s, "wheel speeds"):
            steps = abs(speed) / v_max * (span - zone)
            commands.append(0.0 if steps < 0.5 else math.copysign((zone + steps) / span, speed))
        return commands

    def targets_from_wheel_speeds(self, wheel_speeds_m_s,
                                  dead_zone_steps: float | None = None) -> tuple[int, int, int]:
        """Servo targets that make the wheels turn at these speeds (m/s), dead zone compensated.

        `dead_zone_steps` overrides the configured dead zone (e.g. a controller's estimate).
        Speeds beyond the no-load speed give the end of the range.
        """
        return self.targets_from_commands(self.commands_from_wheel_speeds(wheel_speeds_m_s, dead_zone_steps))

    def wheel_speeds_from_targets(self, targets, dead_zone_steps: float | None = None) -> np.ndarray:
        """Wheel speeds (m/s) these servo targets give: zero in the dead zone, then linear."""
        servo = self.robot.servo
        zone = self._dead_zone(dead_zone_steps)
        values = [int(t) for t in targets]
        if len(values) != 3 or any(not servo.min_target <= t <= servo.max_target for t in values):
            raise ValueError(f"three servo targets {servo.min_target}-{servo.max_target} expected, got {targets!r}")
        speeds = np.zeros(3)
        for i, target in enumerate(values):
            offset = target - servo.neutral
            if abs(offset) <= zone:
                continue
            speeds[i] = math.copysign((abs(offset) - zone) / (self.span_steps - zone) * self.max_wheel_speed_m_s,
                                      offset)
        return speeds * self.direction


class Pose(NamedTuple):
    x_m: float
    y_m: float
    heading_rad: float


class Twist(NamedTuple):
    x_m_s: float
    y_m_s: float
    yaw_rad_s: float


def count_delta(new_count: int, old_count: int) -> int:
    """Signed difference of two 16-bit wrapping counters (valid for |delta| < 2**15)."""
    return ((int(new_count) - int(old_count) + HALF_COUNT_WRAP) % COUNT_WRAP) - HALF_COUNT_WRAP


def world_step(inverse_rows, heading_rad: float, t1: float, t2: float, t3: float):
    """The world-frame displacement (dx, dy, dphi) of three wheel travels (m) through J(0)^-1's rows,
    from the heading `heading_rad`. Plain floats: this runs every control cycle, and numpy's
    per-call cost dominates a 3x3 product."""
    (a, b, c3), (d, e, f), (g, h, i) = inverse_rows
    dx_body, dy_body, dphi = a * t1 + b * t2 + c3 * t3, d * t1 + e * t2 + f * t3, g * t1 + h * t2 + i * t3
    # Rotating by the mid-step heading is second-order accurate when the robot turns while it moves.
    mid = heading_rad + dphi / 2.0
    c, s = math.cos(mid), math.sin(mid)
    return c * dx_body - s * dy_body, s * dx_body + c * dy_body, dphi


class Odometry:
    """World-frame pose from cumulative encoder counts and MCU timestamps.

    The heading is not wrapped, so whole turns stay visible; wrap it where an angle is shown.
    Counts are taken as positive when the wheel turns in its positive direction.
    """

    def __init__(self, robot: Robot, pose=(0.0, 0.0, 0.0), counts=None):
        self.kinematics = Kinematics(robot)
        self.meters_per_count = robot.meters_per_count
        self._inverse_rows = tuple(tuple(float(v) for v in row) for row in self.kinematics.body_jacobian_inverse)
        self.reset(pose, counts)

    def reset(self, pose=(0.0, 0.0, 0.0), counts=None) -> None:
        """Start from `pose`; without `counts` the next update only sets the reference counts."""
        self._pose = Pose(*(float(v) for v in pose))
        self._counts = None if counts is None else tuple(int(c) for c in counts)
        self._time_s: float | None = None
        self._twist = Twist(0.0, 0.0, 0.0)
        self._distance_m = 0.0

    def update(self, counts, t_s: float) -> Pose:
        """Advance the pose by the counts since the last update; `t_s` must increase."""
        counts = tuple(int(c) for c in counts)
        if len(counts) != 3:
            raise ValueError(f"three encoder counts expected, got {counts!r}")
        t_s = float(t_s)
        if self._time_s is not None and not t_s > self._time_s:
            raise ValueError(f"timestamps must increase: {t_s!r} s after {self._time_s!r} s")
        if self._counts is None:
            self._counts, self._time_s = counts, t_s
            return self._pose
        mpc = self.meters_per_count
        dx, dy, dphi = self._advance(*(count_delta(n, o) * mpc for n, o in zip(counts, self._counts)))
        self._distance_m += math.hypot(dx, dy)
        if self._time_s is not None:
            dt = t_s - self._time_s
            self._twist = Twist(dx / dt, dy / dt, dphi / dt)
        self._counts, self._time_s = counts, t_s
        return self._pose

    def shift(self, counts) -> Pose:
        """Moves the pose as if each wheel had turned `counts` (fractional) more: its zero, found
        after the start (host/control/start_offset.py), was that far from the first reading. The
        shift is turned by the heading now rather than at the start: under a millimetre apart."""
        mpc = self.meters_per_count
        self._advance(*(float(c) * mpc for c in counts))
        return self._pose

    def _advance(self, t1: float, t2: float, t3: float):
        dx, dy, dphi = world_step(self._inverse_rows, self._pose.heading_rad, t1, t2, t3)
        self._pose = Pose(self._pose.x_m + dx, self._pose.y_m + dy, self._pose.heading_rad + dphi)
        return dx, dy, dphi

    @property
    def pose(self) -> Pose:
        return self._pose

    @property
    def twist(self) -> Twist:
        """World-frame velocity over the last update (zero before the second reading)."""
        return self._twist

    @property
    def distance_m(self) -> float:
        """Path length since the last reset, summed per update.

        Count quantisation adds jitter to every step, so with about one count per update the sum
        runs some 10 % long; the pose itself does not accumulate that jitter.
        """
        return self._distance_m
