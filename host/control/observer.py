"""Wheel speed estimation from quantised encoder travel: a two-state Kalman filter per wheel.

One count is 3.3 mm; over a 15 ms sample that is 0.22 m/s, so differencing counts is useless
for speed. The filter's state is (travel s, speed v) with dv/dt = a v + b u (the model, with the
command that was in effect) and the measurement s, whose quantisation noise has variance
count^2 / 12. Written in plain floats: it runs three times per 15 ms cycle.
"""
from __future__ import annotations

import math


class WheelObserver:
    def __init__(self, meters_per_count: float, accel_noise_m_s2: float = 0.3, encoder_noise_counts: float = 0.0,
                 quantisation_scale: float = 1.0, learn_noise_s: float = 0.0):
        self.r = self.r_floor = meters_per_count ** 2 * (quantisation_scale / 12.0 + encoder_noise_counts ** 2)
        # With learn_noise_s > 0 the measurement variance is learnt from the innovations over
        # about that many seconds (E[nu^2] = P11 + R), so jittery encoders are averaged more.
        self.learn_noise_s = learn_noise_s
        self._nu2 = self.r
        self.q = accel_noise_m_s2 ** 2
        self.s = self.v = 0.0
        self.p11, self.p12, self.p22 = self.r, 0.0, 1.0

    def reset(self, travel_m: float) -> None:
        self.s, self.v = travel_m, 0.0
        self.p11, self.p12, self.p22 = self.r, 0.0, 0.01

    def predict(self, dt: float, a: float, b: float, u: float) -> None:
        """Propagates the state over dt with dv/dt = a v + b u (u held)."""
        if a < -1e-9:
            e = math.exp(a * dt)
            v_ss = -b * u / a
            ds = v_ss * dt + (self.v - v_ss) * (e - 1.0) / a
            dv_dv = e
            ds_dv = (e - 1.0) / a
            self.v = v_ss + (self.v - v_ss) * e
        else:
            ds = self.v * dt + 0.5 * b * u * dt * dt
            dv_dv, ds_dv = 1.0, dt
            self.v += b * u * dt
        self.s += ds
        # P <- F P F^T + G q G^T, F = [[1, ds_dv], [0, dv_dv]], white acceleration noise.
        p11, p12, p22 = self.p11, self.p12, self.p22
        n11 = p11 + 2 * ds_dv * p12 + ds_dv * ds_dv * p22
        n12 = dv_dv * (p12 + ds_dv * p22)
        n22 = dv_dv * dv_dv * p22
        q = self.q
        self.p11 = n11 + q * dt ** 3 / 3.0
        self.p12 = n12 + q * dt ** 2 / 2.0
        self.p22 = n22 + q * dt

    def correct(self, travel_m: float, dt: float = 0.0) -> None:
        innovation = travel_m - self.s
        if self.learn_noise_s > 0.0 and dt > 0.0:
            w = min(1.0, dt / self.learn_noise_s)
            self._nu2 += w * (innovation * innovation - self._nu2)
            self.r = max(self.r_floor, self._nu2 - self.p11)
        s = self.p11 + self.r
        k1, k2 = self.p11 / s, self.p12 / s
        self.s += k1 * innovation
        self.v += k2 * innovation
        p11, p12, p22 = self.p11, self.p12, self.p22
        self.p11 = (1 - k1) * p11
        self.p12 = (1 - k1) * p12
        self.p22 = p22 - k2 * p12
