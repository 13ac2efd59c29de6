"""Nominal wheel-drive model from the robot description: first-order motor with a dead zone.

dv/dt = -(1/tau) v + (v_max/tau) DZ(u), DZ(u) = sign(u) (|u| - delta) / (1 - delta) for |u| > delta.
Written linear in its parameters beyond the dead zone: dv/dt = a v + b (u - delta sign(u)) with
a = -1/tau and b = v_max / (tau (1 - delta)); delta = dead_zone_steps / span. u is the servo
command as a fraction of the span, one span for both directions (host/robot.py requires it): the
target is neutral + u * span times the wheel's direction, by host/kinematics.py's one formula
(`Kinematics.targets_from_commands`), which every controller sends its commands through.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from host.kinematics import servo_span_steps


@dataclass(frozen=True)
class WheelModel:
    a: float  # 1/s
    b: float  # m/s^2 per unit command
    dead_zone: float  # fraction of the span
    v_max_m_s: float
    span_steps: int
    neutral: int

    @classmethod
    def nominal(cls, robot) -> WheelModel:
        tau = robot.motor.time_constant_s
        span = servo_span_steps(robot.servo)
        delta = robot.motor.dead_zone_steps / span
        v_max = robot.max_wheel_speed_m_s
        return cls(-1.0 / tau, v_max / (tau * (1.0 - delta)), delta, v_max, span, robot.servo.neutral)

    def steady_command(self, v_m_s: float) -> float:
        """The command u (before dead-zone compensation) that holds speed v: -a v / b."""
        return -self.a * v_m_s / self.b


def compensate_dead_zone(u: float, dead_zone: float, rest: float = 1e-3) -> float:
    """psi(u): adds the dead-zone width in the direction of u, the exact inverse of the dead zone,
    so the three wheels keep their speed ratios even at the smallest commands (a faded inverse
    leaves the slow wheels inside the dead zone while the fast one turns: the robot yaws).
    |u| below `rest` (an eighth of a servo step) is a wheel at rest: no chatter at standstill."""
    if abs(u) < rest or dead_zone <= 0.0:
        return 0.0 if abs(u) < rest else u
    return u + math.copysign(dead_zone, u)


def actuate(commands, dead_zones):
    """The three wheel commands as sent: psi(u) added, clipped to [-1, 1]. Returns (sent commands,
    what acts linearly on each motor beyond its dead zone, whether any was clipped)."""
    sent, linear, clipped = [], [], False
    for u, d in zip(commands, dead_zones):
        out = compensate_dead_zone(u, d)
        if abs(out) > 1.0:
            clipped, out = True, (1.0 if out > 0 else -1.0)
        sent.append(out)
        linear.append(0.0 if abs(out) <= d else out - (d if out > 0 else -d))
    return sent, linear, clipped
