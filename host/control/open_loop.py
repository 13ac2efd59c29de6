"""Baseline: the paper's basic scheme, open-loop inverse kinematics of the reference velocity."""
from __future__ import annotations

import math

from host.control.base import Command, Measurement, ReferenceFn
from host.control.wheel_model import WheelModel, compensate_dead_zone
from host.kinematics import Kinematics


class OpenLoopController:
    """Wheel speeds from the reference's world velocity at the reference heading, through the
    inverse kinematics and the nominal motor map (with its nominal dead zone); no feedback."""

    name = "open"

    def __init__(self, robot, cfg=None):
        self.kin = Kinematics(robot)
        self.nominal = WheelModel.nominal(robot)

    def reset(self, m: Measurement) -> None:
        pass

    def shift_travel(self, travel_m) -> None:
        pass  # it reads no travel

    def step(self, m: Measurement, reference: ReferenceFn) -> Command:
        ref = reference(m.t_s)
        c, s = math.cos(ref.heading_rad), math.sin(ref.heading_rad)
        bx, by = c * ref.vx_m_s + s * ref.vy_m_s, -s * ref.vx_m_s + c * ref.vy_m_s
        speeds, factor = self.kin.saturate(self.kin.wheel_speeds_from_body_twist(bx, by, ref.wz_rad_s))
        commands = [compensate_dead_zone(self.nominal.steady_command(float(v)), self.nominal.dead_zone)
                    for v in speeds]
        commands = [max(-1.0, min(1.0, u)) for u in commands]
        return Command(self.kin.targets_from_commands(commands), factor < 1.0,
                       sum(abs(u) for u in commands), {})
