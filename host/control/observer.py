"""Wheel speed estimation from quantised encoder travel: a three-state Kalman filter per wheel.

One count is 3.3 mm; over a 15 ms sample that is 0.22 m/s, so differencing counts is useless
for speed. The filter's state is (travel s, speed v, acceleration bias w) with
dv/dt = a v + b u + w (the model, with the command that was in effect) and the measurement s,
whose quantisation noise has variance count^2 / 12. The bias w takes up what the model gets
wrong (a weak motor, a dead zone wider than believed): without it the speed estimate leans on
the model, a wheel that lags its command is seen as keeping up, and the adaptive laws, fed the
estimate, see too little of the mismatch they are there to learn (docs/control.md). A bias
noise of 0 keeps w at 0: the two-state filter. Written in plain floats (a hand-written 3x3
filter, not a library one): it runs three times per 15 ms cycle, where numpy's per-call cost
would be most of the step.
"""
from __future__ import annotations

import math


class WheelObserver:
    def __init__(self, meters_per_count: float, accel_noise_m_s2: float = 0.3, encoder_noise_counts: float = 0.0,
                 quantisation_scale: float = 1.0, learn_noise_s: float = 0.0, bias_noise_m_s3: float = 0.0):
        self.r = self.r_floor = meters_per_count ** 2 * (quantisation_scale / 12.0 + encoder_noise_counts ** 2)
        # With learn_noise_s > 0 the measurement variance is learnt from the innovations over
        # about that many seconds (E[nu^2] = P11 + R), so jittery encoders are averaged more.
        self.learn_noise_s = learn_noise_s
        self._nu2 = self.r
        self.q = accel_noise_m_s2 ** 2
        self.q_w = bias_noise_m_s3 ** 2
        self.s = self.v = self.w = 0.0
        self._p = [self.r, 0.0, 0.0, 1.0, 0.0, 0.0]  # p11 p12 p13 p22 p23 p33

    def reset(self, travel_m: float) -> None:
        self.s, self.v, self.w = travel_m, 0.0, 0.0
        self._p = [self.r, 0.0, 0.0, 0.01, 0.0, 0.0]

    def predict(self, dt: float, a: float, b: float, u: float) -> None:
        """Propagates the state over dt with dv/dt = a v + b u + w (u held)."""
        drive = b * u + self.w
        if a < -1e-9:
            e = math.exp(a * dt)
            v_ss = -drive / a
            ds_dv = (e - 1.0) / a
            ds = v_ss * dt + (self.v - v_ss) * ds_dv
            dv_dv = e
            dv_dw = ds_dv
            ds_dw = -(dt - ds_dv) / a
            self.v = v_ss + (self.v - v_ss) * e
        else:
            ds = self.v * dt + 0.5 * drive * dt * dt
            dv_dv, ds_dv, dv_dw, ds_dw = 1.0, dt, dt, 0.5 * dt * dt
            self.v += drive * dt
        self.s += ds
        # P <- F P F^T + Q, F = [[1, ds_dv, ds_dw], [0, dv_dv, dv_dw], [0, 0, 1]]; white
        # acceleration noise on v, a random walk on w.
        p11, p12, p13, p22, p23, p33 = self._p
        f12, f13, f22, f23 = ds_dv, ds_dw, dv_dv, dv_dw
        r1 = (p11 + f12 * p12 + f13 * p13, p12 + f12 * p22 + f13 * p23, p13 + f12 * p23 + f13 * p33)
        r2 = (f22 * p12 + f23 * p13, f22 * p22 + f23 * p23, f22 * p23 + f23 * p33)
        q, q_w = self.q, self.q_w
        self._p = [r1[0] + f12 * r1[1] + f13 * r1[2] + q * dt ** 3 / 3.0,
                   f22 * r1[1] + f23 * r1[2] + q * dt ** 2 / 2.0,
                   r1[2],
                   f22 * r2[1] + f23 * r2[2] + q * dt,
                   r2[2],
                   p33 + q_w * dt]

    def correct(self, travel_m: float, dt: float = 0.0) -> None:
        p11, p12, p13, p22, p23, p33 = self._p
        innovation = travel_m - self.s
        if self.learn_noise_s > 0.0 and dt > 0.0:
            weight = min(1.0, dt / self.learn_noise_s)
            self._nu2 += weight * (innovation * innovation - self._nu2)
            self.r = max(self.r_floor, self._nu2 - p11)
        s = p11 + self.r
        k1, k2, k3 = p11 / s, p12 / s, p13 / s
        self.s += k1 * innovation
        self.v += k2 * innovation
        self.w += k3 * innovation
        self._p = [p11 - k1 * p11, p12 - k1 * p12, p13 - k1 * p13,
                   p22 - k2 * p12, p23 - k2 * p13, p33 - k3 * p13]
