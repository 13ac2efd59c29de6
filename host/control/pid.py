"""Baseline: per-wheel PID on the wheel speed (with feedforward and anti-windup) under the same outer loop."""
from __future__ import annotations

from host.control.base import Command, Measurement, ReferenceFn
from host.control.nominal_loop import NominalWheelController
from host.control.wheel_model import WheelModel, actuate


class WheelPid:
    """u = feedforward(v_ref) + (kp e + ki int e + kd de/dt) / g, g the nominal speed per unit
    command; the integral is clamped and stops while the output is saturated."""

    def __init__(self, nominal: WheelModel, kp: float, ki: float, kd: float, limit: float):
        self.nominal = nominal
        self.g = -nominal.b / nominal.a
        self.kp, self.ki, self.kd, self.limit = kp, ki, kd, limit
        self.integral = 0.0
        self.e_prev = 0.0

    def command(self, dt: float, v_ref: float, v: float, saturated: bool) -> float:
        e = v_ref - v
        if not saturated:
            self.integral = max(-self.limit, min(self.limit, self.integral + self.ki * e * dt / self.g))
        de = (e - self.e_prev) / dt if dt > 0 else 0.0
        self.e_prev = e
        return self.nominal.steady_command(v_ref) + (self.kp * e + self.kd * de) / self.g + self.integral


class PidController(NominalWheelController):
    name = "pid"

    def __init__(self, robot, cfg):
        super().__init__(robot, cfg)
        self.pids = [WheelPid(self.nominal, cfg["pid.kp"], cfg["pid.ki"], cfg["pid.kd"], cfg["pid.integral_limit"])
                     for _ in range(3)]

    def step(self, m: Measurement, reference: ReferenceFn) -> Command:
        v_hat = self.bank.update(m.t_s, m.travel_m, self._model)
        v_ref, factor = self.outer.wheel_speeds(m.pose, reference(m.t_s), m.dt_s, self.saturated)
        wanted = [pid.command(m.dt_s, vr, v, self.saturated) for pid, vr, v in zip(self.pids, v_ref, v_hat)]
        commands, linear, clipped = actuate(wanted, (self.nominal.dead_zone,) * 3)
        saturated = clipped or factor < 1.0
        self.bank.history.add(m.t_s + m.delay_s, tuple(linear))
        self.saturated = saturated
        return Command(self.kin.targets_from_commands(commands), saturated,
                       sum(abs(c) for c in commands), dict(v_hat=v_hat, v_ref=v_ref))
