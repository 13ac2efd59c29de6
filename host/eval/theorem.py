"""Theorem 1 checked in simulation: V(t) = e'Pe + weighted squared parameter errors, on mismatch runs.

The emulator knows the true motor, so each wheel's V (host/control/adaptive_wheel.py) is
computed from the true parameters at every sample, together with the estimates, which must stay
inside the projection set.
"""
from __future__ import annotations

import math

from host.eval.cases import DISTURBANCES
from host.eval.runner import run_case


def true_parameters(robot, disturbance: str):
    """(a, b, dead zone fraction) of the emulated motors under a disturbance, in the controller's
    parameterisation dv/dt = a v + b (u - d sign u)."""
    options = DISTURBANCES[disturbance].options
    gain = options.get("gain", 1.0)
    span = robot.servo.max_target - robot.servo.neutral
    d = options.get("dead_zone_steps", robot.motor.dead_zone_steps) / span
    tau = robot.motor.time_constant_s
    return -1.0 / tau, gain * robot.max_wheel_speed_m_s / (tau * (1.0 - d)), d


def lyapunov_trace(robot, cfg, scenario: str, disturbance: str, seed: int = 1):
    """Runs FAPC and returns (times, V of each wheel per sample, estimates per sample, settings)."""
    a_true, b_true, d_true = true_parameters(robot, disturbance)
    times, values, estimates = [], [], []
    holder = {}

    def on_sample(row, command, m):
        ctrl = holder.get("ctrl")
        emu = holder.get("emu")
        if ctrl is None:
            return
        speeds = emu.plant.wheel_speeds_rad_s
        v = [w.lyapunov(speeds[i] * robot.wheels.radius_m, a_true, b_true, d_true) for i, w in enumerate(ctrl.wheels)]
        times.append(row["t_s"])
        values.append(v)
        estimates.append([[(r.a, r.b) for r in w.rules] + [w.d_hat] for w in ctrl.wheels])

    def on_start(session):
        holder["ctrl"], holder["emu"] = session.controller, session.emulator

    metrics, record, ctrl = run_case("fapc", scenario, disturbance, robot, cfg, seed, on_sample=on_sample,
                                     on_start=on_start)
    return times, values, estimates, ctrl.settings, metrics


def inside_projection(estimates, settings) -> bool:
    s = settings
    for per_wheel in estimates:
        for wheel in per_wheel:
            *rules, d = wheel
            if not 0.0 <= d <= s.d_max + 1e-12:
                return False
            for a, b in rules:
                if not (-s.a_max - 1e-12 <= a <= 0.0 and s.b_min - 1e-12 <= b <= s.b_max + 1e-12):
                    return False
    return True


def summary(times, values, transient_s: float = 2.0) -> dict:
    v0 = [sum(v) for v in values[:1]][0]
    after = [sum(v) for t, v in zip(times, values) if t >= transient_s]
    return dict(v_initial=v0, v_max_after_transient=max(after), v_final=sum(values[-1]),
                v_max=max(sum(v) for v in values), finite=all(math.isfinite(sum(v)) for v in values))
