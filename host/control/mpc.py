"""Baseline: offset-free linear MPC of the three wheel speeds (disturbance state, OSQP) under the same outer loop.

Per wheel, the nominal first-order model (wheel_model.py) discretised over the telemetry period,
x_{k+1} = A x_k + B u_k + d, u the command beyond the dead zone. The disturbance d is the wheel
observer's acceleration bias (observer.py: a Kalman filter on travel, speed and bias, the
augmented-state observer of offset-free MPC, Pannocchia and Rawlings 2003), held constant over
the horizon: a gain or load error shows in it, and the plan reaches the reference despite it.
The link delay is taken out as FAPC does it: the speeds and the pose are predicted to the instant
the command takes effect, through the commands already on their way and the same model with its
bias; the plan starts there. Over the horizon the outer loop's wheel speed reference (for that
instant) moves on as the trajectory's own wheel speeds do (`mpc.preview`; else it is held): the
loop itself is not called ahead, as it holds state (integrals, rate limit) that calling it would
move. The plan's grid is the telemetry period, the samples' nominal spacing. Bounds:
|u| <= 1 - dead zone, what actuate() can send beyond the nominal dead zone unclipped.
"""
from __future__ import annotations

import math

import numpy as np

from host.control.base import Command, Measurement, ReferenceFn, to_map
from host.control.mpc_qp import SpeedPlanQp
from host.control.nominal_loop import NominalWheelController
from host.control.outer_loop import wheel_speeds_of
from host.control.wheel_bank import WheelBank
from host.control.wheel_model import actuate

PREVIEW_SAMPLES = 5  # trajectory samples over the horizon, interpolated between: the path bends over
                     # tenths of a second, and 20 evaluations a cycle would cost more than the solve
AT_BOUND = 1e-3  # a planned move this close to its bound is saturated (the outer loop's anti-windup)


def discretised(a: float, b: float, dt_s: float) -> tuple[float, float, float]:
    """(A, B, G) of v_{k+1} = A v_k + B u_k + G w over dt with u and the bias w held: exact."""
    e = math.exp(a * dt_s)
    g = (e - 1.0) / a if a < -1e-9 else dt_s
    return e, b * g, g


class MpcController(NominalWheelController):
    name = "mpc"

    def __init__(self, robot, cfg):
        super().__init__(robot, cfg)
        self.bank = WheelBank(robot.meters_per_count, self.kin.body_jacobian_inverse,
                              learn_noise_s=cfg["estimation.learn_noise_s"],
                              bias_noise_m_s3=cfg["mpc.disturbance_noise_m_s3"])
        a_d, b_d, self._g = discretised(self.nominal.a, self.nominal.b, robot.link.telemetry_period_s)
        self.u_max = 1.0 - self.nominal.dead_zone
        self.qp = SpeedPlanQp(a_d, b_d, int(cfg["mpc.horizon_steps"]), 3, self.u_max, cfg["mpc.move_weight"],
                              int(cfg["mpc.max_iterations"]), cfg["mpc.tolerance"])
        self.u_prev = [0.0, 0.0, 0.0]
        self.preview = cfg["mpc.preview"]
        self.dt_s = robot.link.telemetry_period_s
        self._rows = tuple(tuple(float(v) for v in row) for row in self.kin.body_jacobian)
        # Linear interpolation from the trajectory's samples to the plan's steps 1..N, as one matrix.
        knots = np.linspace(0.0, self.qp.n, PREVIEW_SAMPLES)
        self._knot_times = knots * self.dt_s
        self._interpolate = np.array([np.interp(k, knots, np.eye(PREVIEW_SAMPLES)[j])
                                      for k in range(1, self.qp.n + 1) for j in range(PREVIEW_SAMPLES)]
                                     ).reshape(self.qp.n, PREVIEW_SAMPLES)

    def _previewed(self, reference: ReferenceFn, t0_s: float, v_ref, factor: float) -> np.ndarray:
        """Each wheel's reference over the horizon (3 x N): the outer loop's, plus how the
        trajectory's own wheel speeds change ahead of t0 (its feedforward through the Jacobian),
        scaled by the outer loop's saturation factor as its references are."""
        rows = self._rows
        ahead = np.array([wheel_speeds_of(rows, p.heading_rad, p.vx_m_s, p.vy_m_s, p.wz_rad_s)
                          for p in (reference(t0_s + t) for t in self._knot_times)])
        return np.asarray(v_ref)[:, None] + factor * (self._interpolate @ (ahead - ahead[0])).T

    def reset(self, m: Measurement) -> None:
        self.bank.reset(m.t_s, m.travel_m, m.pose)
        self.outer.reset()
        self.qp.reset()
        self.u_prev = [0.0, 0.0, 0.0]

    def step(self, m: Measurement, reference: ReferenceFn) -> Command:
        v_hat = self.bank.update(m.t_s, m.travel_m, self._model)
        v_pred, pose_pred = self.bank.predict(m.t_s, m.delay_s, self.bank.pose, self._model)
        ref = reference(m.t_s + m.delay_s)
        v_ref, factor = self.outer.wheel_speeds(to_map(m.correction, pose_pred), ref, m.dt_s, self.saturated)
        d = [obs.w * self._g for obs in self.bank.observers]
        plan_ref = self._previewed(reference, m.t_s + m.delay_s, v_ref, factor) if self.preview else v_ref
        moves, converged = self.qp.solve(v_pred, d, plan_ref, self.u_prev)
        commands, linear, clipped = actuate(moves, (self.nominal.dead_zone,) * 3)
        saturated = clipped or factor < 1.0 or any(abs(u) >= self.u_max - AT_BOUND for u in moves)
        self.bank.history.add(m.t_s + m.delay_s, tuple(linear))
        self.u_prev = list(linear)
        self.saturated = saturated
        return Command(self.kin.targets_from_commands(commands), saturated, sum(abs(c) for c in commands),
                       dict(v_hat=v_hat, v_ref=v_ref, v_pred=v_pred, disturbance=d, converged=converged,
                            fallbacks=self.qp.fallbacks, horizon_s=m.delay_s))
