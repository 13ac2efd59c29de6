"""One wheel's fuzzy adaptive loop: reference model (13), adaptive laws (18) with projection, law (19).

Per wheel the state is the speed v (scalar), so P of (17) is a scalar and p_1 = P. Each rule i
holds estimates (a_hat_i, b_hat_i) of its local model; one dead-zone estimate d_hat feeds psi(u).
With e = v - v_m and the applied command u, the error obeys
    de/dt = a_m e + sum_i h_i [(a - a_hat_i) v + (b - b_hat_i) u] + b (d_hat - d) sign(u),
so V = P e^2 + sum_i [(a - a_hat_i)^2 / gamma_a + (b - b_hat_i)^2 / gamma_b] + b (d - d_hat)^2 / gamma_d
decreases under the laws below (docs/control.md); projection keeps every estimate in a box, so
they are bounded by construction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from host.control.fuzzy import LocalModel, blend, memberships
from host.control.wheel_model import WheelModel


@dataclass(frozen=True)
class AdaptiveSettings:
    tau_m_s: float
    p: float  # P of (17)
    gamma_a: float
    gamma_b: float
    gamma_d: float
    b_min: float
    b_max: float
    a_max: float  # |a_hat| bound
    d_max: float
    ke: float
    ki: float
    min_excitation: float  # |r| / v_max below which adaptation pauses
    centers: tuple[float, ...]
    leakage: float = 0.0  # sigma-modification rate toward the nominal model, 1/s
    error_dead_band: float = 0.0  # |e| below this (m/s) is noise: no adaptation


class AdaptiveWheel:
    def __init__(self, nominal: WheelModel, s: AdaptiveSettings):
        self.nominal, self.s = nominal, s
        self.rules = [LocalModel(nominal.a, nominal.b) for _ in s.centers]
        self.d_hat = nominal.dead_zone
        self.v_m = 0.0
        self.r_prev = 0.0
        self.e_int = 0.0
        self.e = 0.0
        self.excess = 0.0  # applied minus wanted command: what saturation took away

    def _h(self, v: float) -> list[float]:
        return memberships(v / self.nominal.v_max_m_s, self.s.centers)

    def blended(self, v: float) -> tuple[float, float]:
        return blend(self._h(v), self.rules)

    def top_speeds(self) -> tuple[float, float]:
        """(forward, reverse) speed the adapted model settles at under full command, m/s: the fixed
        point of v = -b_hat(v) (1 - d_hat) / a_hat(v), from the nominal no-load speed. Capped at
        twice that speed, since a_hat may adapt to 0. Beyond the outer centres only the outer
        rule fires, so a first step that lands there is the fixed point (the usual case: one
        evaluation per direction within the controller's budget)."""
        v_max = self.nominal.v_max_m_s
        cap = 2.0 * v_max
        out = []
        for sign, shoulder in ((1.0, self.s.centers[-1] * v_max), (-1.0, -self.s.centers[0] * v_max)):
            v = sign * v_max
            for _ in range(3):
                a, b = self.blended(v)
                v = sign * min(cap, b * (1.0 - self.d_hat) / max(-a, 1e-9))
                if abs(v) >= shoulder:
                    break
            out.append(abs(v))
        return out[0], out[1]

    def reference_step(self, dt: float) -> None:
        """(13) discretised exactly over the irregular interval, r held (zero-order hold). The
        command saturation took away drives the model too (a modified reference model, Karason
        and Annaswamy 1994): e then measures the parameter error alone, and adaptation can go on
        while a wheel is saturated, which is when a weak motor shows itself."""
        _, b = self.blended(self.v_m)
        r = self.r_prev + self.s.tau_m_s * b * self.excess
        self.v_m = r + (self.v_m - r) * math.exp(-dt / self.s.tau_m_s)

    def adapt(self, dt: float, v: float, u_applied: float) -> None:
        """(18) at the sample t_k, with the command that was acting on the motor then."""
        s = self.s
        self.e = e = v - self.v_m
        excited = abs(self.r_prev) >= s.min_excitation * self.nominal.v_max_m_s and abs(u_applied) > 1e-6
        if not excited:
            return
        # Robust form of (18): an error inside the dead band (encoder noise, quantisation) drives
        # nothing, and sigma-modification pulls every estimate gently back to the nominal model,
        # so noise and the loop's delay cannot make them drift (Ioannou and Sun, ch. 8).
        pe = s.p * (e - math.copysign(s.error_dead_band, e)) if abs(e) > s.error_dead_band else 0.0
        h = self._h(v)
        nominal, leak = self.nominal, s.leakage
        for w, rule in zip(h, self.rules):
            if w == 0.0:
                continue
            da = s.gamma_a * w * pe * v - leak * w * (rule.a - nominal.a)
            db = s.gamma_b * w * pe * u_applied - leak * w * (rule.b - nominal.b)
            rule.a = min(0.0, max(-s.a_max, rule.a + dt * da))
            # Projection of (18): b_hat_i stays within [b_min, b_max]; at a bound the law only
            # moves it back inside.
            rule.b = min(s.b_max, max(s.b_min, rule.b + dt * db))
        dd = -s.gamma_d * pe * math.copysign(1.0, u_applied) - leak * (self.d_hat - nominal.dead_zone)
        self.d_hat = min(s.d_max, max(0.0, self.d_hat + dt * dd))

    def control(self, dt: float, v_pred: float, r: float, saturated: bool) -> float:
        """(19) at the application instant: the command u (before psi) that makes the predicted
        speed follow the reference model, plus feedback on e and its integral."""
        s = self.s
        h = self._h(v_pred)
        a_m, b_m = -1.0 / s.tau_m_s, 1.0 / s.tau_m_s
        if not saturated:
            self.e_int = max(-0.5, min(0.5, self.e_int + self.e * dt))
        u = 0.0
        for w, rule in zip(h, self.rules):
            if w:
                u += w * ((a_m - rule.a) * v_pred + b_m * r - s.ke * self.e - s.ki * self.e_int) / rule.b
        self.r_prev = r
        return u

    def lyapunov(self, v_true: float, a_true: float, b_true: float, d_true: float) -> float:
        """V(t) with the true parameters (known in emulation): the quantity Theorem 1 bounds."""
        s = self.s
        e = v_true - self.v_m
        v = s.p * e * e
        for rule in self.rules:
            if s.gamma_a > 0:
                v += (a_true - rule.a) ** 2 / s.gamma_a
            if s.gamma_b > 0:
                v += (b_true - rule.b) ** 2 / s.gamma_b
        if s.gamma_d > 0:
            v += b_true * (d_true - self.d_hat) ** 2 / s.gamma_d
        return v
