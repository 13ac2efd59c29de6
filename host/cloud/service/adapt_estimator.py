"""The cloud's slow adaptive law: batch least squares of each wheel's rule models (a_i, b_i) and dead zone d.

Each wheel obeys, beyond its dead zone, dv/dt = sum_i h_i (a_i v + b_i (u - d sign u)) (docs/control.md).
Integrated over a window of W consecutive samples (t_s .. t_e) this is linear in w = (a, b, -d b):

    v(t_e) - v(t_s) = sum_i a_i int h_i v dt + b_i int h_i u dt - d b_i int h_i sign(u) dt
                    = w . z,   z = (sum h_i v dt, sum h_i u dt, sum h_i sign(u) dt)

with v the robot's speed estimate (trapezoids between samples) and u the command that acted over
each interval. (The raw encoder travel in place of int v dt was tried: its 3.3 mm quantisation
swamps the small part of int v dt that is not collinear with int u dt, and a and b come out at
half their values; the observer's estimate does not.) The windows' sufficient statistics (S_zz, S_zy, with
exponential forgetting) give the cost; a Gauss-Newton iteration in theta = (a, b, d) adds a
prior toward the nominal model (tight on a, loose on b and d: while cruising only the balance
a v + b u is seen, and the prior says which parameter explains it) and projects every step onto
the same box as the robot's projection of (18).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WINDOW = 4            # sample intervals per regression window (~60 ms at 15 ms; 8 biased b low by 10-20 %)
NOISE_M_S = 0.01      # assumed noise of a window's speed difference: sets the prior's weight
PRIOR_REL = (0.1, 0.5, 0.5)   # prior standard deviation of a, b, d, relative to nominal
U_MARGIN = 0.05       # samples need |u| above the dead-zone estimate plus this (model valid there)


@dataclass(frozen=True)
class Box:
    a_max: float
    b_min: float
    b_max: float
    d_max: float


class WheelEstimator:
    def __init__(self, a0: float, b0: float, d0: float, rules: int, box: Box):
        self.rules, self.box = rules, box
        self.theta0 = np.array([a0] * rules + [b0] * rules + [d0], dtype=float)
        sigma = np.array([PRIOR_REL[0] * abs(a0)] * rules + [PRIOR_REL[1] * b0] * rules
                         + [max(PRIOR_REL[2] * d0, 0.02)])
        self.lam = np.diag((NOISE_M_S / sigma) ** 2)
        n = 3 * rules
        self.szz, self.szy, self.syy = np.zeros((n, n)), np.zeros(n), 0.0
        self.windows, self.n_eff = 0, 0.0  # windows seen; their weight after forgetting
        self.theta = self.theta0.copy()
        # The window being filled: summed z, intervals in it, speed at its start.
        self._z, self._count, self._v0 = np.zeros(n), 0, 0.0

    @property
    def d(self) -> float:
        return float(self.theta[-1])

    def decay(self, factor: float) -> None:
        self.szz *= factor
        self.szy *= factor
        self.syy *= factor
        self.n_eff *= factor

    def interval(self, ok: bool, v_start: float, v_end: float, h_mid, u: float, sgn: float, dt: float) -> None:
        """One sample interval; a bad one (dead zone, gap) ends the window being filled."""
        if not ok:
            self._count = 0
            return
        if self._count == 0:
            self._z[:] = 0.0
            self._v0 = v_start
        r = self.rules
        self._z[:r] += h_mid * (0.5 * (v_start + v_end) * dt)
        self._z[r:2 * r] += h_mid * (u * dt)
        self._z[2 * r:] += h_mid * (sgn * dt)
        self._count += 1
        if self._count == WINDOW:
            y = v_end - self._v0
            self.szz += np.outer(self._z, self._z)
            self.szy += self._z * y
            self.syy += y * y
            self.windows += 1
            self.n_eff += 1.0
            self._count = 0

    def floor(self) -> float:
        return self.d + U_MARGIN

    def _clip(self, theta: np.ndarray) -> np.ndarray:
        r, b = self.rules, self.box
        theta[:r] = np.clip(theta[:r], -b.a_max, 0.0)
        theta[r:2 * r] = np.clip(theta[r:2 * r], b.b_min, b.b_max)
        theta[-1] = min(b.d_max, max(0.0, theta[-1]))
        return theta

    def solve(self, iterations: int = 8) -> np.ndarray:
        """Projected Gauss-Newton from the last estimate on the data cost plus the prior."""
        r = self.rules
        theta = self.theta.copy()
        eye = np.eye(r)
        for _ in range(iterations):
            a, b, d = theta[:r], theta[r:2 * r], theta[-1]
            w = np.concatenate([a, b, -d * b])
            jac = np.zeros((3 * r, 2 * r + 1))
            jac[:r, :r] = eye
            jac[r:2 * r, r:2 * r] = eye
            jac[2 * r:, r:2 * r] = -d * eye
            jac[2 * r:, -1] = -b
            grad = jac.T @ (self.szz @ w - self.szy) + self.lam @ (theta - self.theta0)
            hess = jac.T @ self.szz @ jac + self.lam
            step = np.linalg.solve(hess, grad)
            theta = self._clip(theta - step)
            if float(np.max(np.abs(step))) < 1e-6:
                break
        self.theta = theta
        return theta

    def support(self) -> list[float]:
        """Per rule: the data's weight on b_i against the prior's (0: no data, >> 1: data dominate)."""
        r = self.rules
        return [float(self.szz[r + i, r + i] / self.lam[r + i, r + i]) for i in range(r)]

    def residual_rms(self) -> float | None:
        """RMS misfit of a window's speed difference under the estimate (m/s)."""
        if self.n_eff < 1e-9:
            return None
        r = self.rules
        a, b, d = self.theta[:r], self.theta[r:2 * r], self.theta[-1]
        w = np.concatenate([a, b, -d * b])
        cost = max(0.0, float(w @ self.szz @ w - 2 * w @ self.szy + self.syy))
        return math.sqrt(cost / self.n_eff)

    def estimate(self) -> dict:
        r = self.rules
        return {"a": self.theta[:r].tolist(), "b": self.theta[r:2 * r].tolist(), "dead_zone": float(self.theta[-1]),
                "support": self.support(), "windows": self.windows, "residual_rms_m_s": self.residual_rms()}
