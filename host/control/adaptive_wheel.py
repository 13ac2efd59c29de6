"""One wheel's fuzzy adaptive loop: reference model (13), adaptive laws (18) with projection, law (19).

Per wheel the state is the speed v (scalar), so P of (17) is a scalar and p_1 = P. Each rule i
holds estimates (a_hat_i, b_hat_i) of its local model; one dead-zone estimate d_hat feeds psi(u).
With e = v - v_m and the applied command u, the error obeys
    de/dt = a_m e + sum_i h_i [(a - a_hat_i) v + (b - b_hat_i) u] + b (d_hat - d) sign(u),
so V = P e^2 + sum_i [(a - a_hat_i)^2 / gamma_a + (b - b_hat_i)^2 / gamma_b] + b (d - d_hat)^2 / gamma_d
decreases under the laws below (docs/control.md); projection keeps every estimate in a box, so
they are bounded by construction. The laws are driven by P e + kappa w, w the wheel observer's
estimate of the bracketed mismatch (composite adaptation): where w equals it, dV/dt gains
-2 kappa w^2.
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
    residual_weight: float = 0.0  # kappa: the observer's acceleration residual against P e in (18)


TOP_SPEED_CAP = 2.0  # times the no-load speed: the top speed reported when the model never settles


def _first_root(f, edges) -> float:
    """The first zero of f from edges[0] on, f quadratic between consecutive edges (fitted there
    through three points, so exact); edges[-1] if f stays below zero."""
    lo, f_lo = edges[0], f(edges[0])
    for hi in edges[1:]:
        mid = 0.5 * (lo + hi)
        f_mid, f_hi = f(mid), f(hi)
        # f(x) = c0 + c1 u + c2 u^2 with u = (x - lo) / (hi - lo): through (0, f_lo), (1/2, f_mid), (1, f_hi).
        c0, c2 = f_lo, 2.0 * (f_hi + f_lo) - 4.0 * f_mid
        c1 = f_hi - f_lo - c2
        if abs(c2) < 1e-12:
            roots = [-c0 / c1] if abs(c1) > 1e-12 else []
        else:
            disc = c1 * c1 - 4.0 * c2 * c0
            roots = [] if disc < 0 else [(-c1 - math.sqrt(disc)) / (2 * c2), (-c1 + math.sqrt(disc)) / (2 * c2)]
        inside = sorted(u for u in roots if 0.0 <= u <= 1.0)
        if inside:
            return lo + inside[0] * (hi - lo)
        lo, f_lo = hi, f_hi
    return edges[-1]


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
        self._b_control = nominal.b  # the gain the control law divided by: excess acts through it

    def _h(self, v: float) -> list[float]:
        return memberships(v / self.nominal.v_max_m_s, self.s.centers)

    def blended(self, v: float) -> tuple[float, float]:
        return blend(self._h(v), self.rules)

    def top_speeds(self) -> tuple[float, float]:
        """(forward, reverse) speed the adapted model settles at under full command, m/s: the first
        speed from rest where a_hat(v) v + b_hat(v) (1 - d_hat) = 0. Between two rule centres the
        memberships are linear in v, so that balance is a quadratic there: solved exactly, piece
        by piece outward from rest (an iteration of v = -b_hat(v)(1 - d_hat)/a_hat(v) can
        oscillate where the rules differ). Capped at twice the no-load speed, since a_hat may
        adapt to 0."""
        v_max = self.nominal.v_max_m_s
        drive = 1.0 - self.d_hat
        out = []
        for sign in (1.0, -1.0):
            def balance(theta: float) -> float:
                a, b = self.blended(sign * theta * v_max)
                return -a * theta * v_max - b * drive
            edges = [0.0] + sorted(sign * c for c in self.s.centers if sign * c > 0.0) + [TOP_SPEED_CAP]
            out.append(v_max * _first_root(balance, edges))
        return out[0], out[1]

    def commanded(self, wanted: float, applied: float) -> None:
        """The law's u and the command that went out (clipped to the servo's range and the dead
        zone's inverse): what saturation took away enters the reference model (model_input)."""
        self.excess = applied - wanted

    def model_input(self) -> float:
        """The reference model's input from the last control: r, plus what saturation took away
        (a modified reference model, Karason and Annaswamy 1994): e then measures the parameter
        error alone, and adaptation can go on while a wheel is saturated, which is when a weak
        motor shows itself."""
        return self.r_prev + self.s.tau_m_s * self._b_control * self.excess

    def reference_advance(self, pieces) -> None:
        """(13) discretised exactly over (duration, input) pieces of held input. The caller gives
        the inputs at the times their commands act on the motor (the sample plus the link's
        delay), so that v_m at t_k answers the same commands as the measured speed does."""
        for dt, r in pieces:
            self.v_m = r + (self.v_m - r) * math.exp(-dt / self.s.tau_m_s)

    def adapt(self, dt: float, v: float, u_applied: float, r_acting: float, residual: float = 0.0) -> None:
        """(18) at the sample t_k, with the command and the reference that were acting then."""
        s = self.s
        self.e = e = v - self.v_m
        excited = abs(r_acting) >= s.min_excitation * self.nominal.v_max_m_s and abs(u_applied) > 1e-6
        if not excited:
            return
        # Robust form of (18): an error inside the dead band (encoder noise, quantisation) drives
        # nothing, and sigma-modification pulls every estimate gently back to the nominal model,
        # so noise and the loop's delay cannot make them drift (Ioannou and Sun, ch. 8).
        pe = s.p * (e - math.copysign(s.error_dead_band, e)) if abs(e) > s.error_dead_band else 0.0
        # Composite adaptation (Slotine and Li): the observer's acceleration bias is the model's
        # prediction error, there even while the feedback holds e small.
        pe += s.residual_weight * residual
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
        inverse_b = 0.0
        for w, rule in zip(h, self.rules):
            if w:
                u += w * ((a_m - rule.a) * v_pred + b_m * r - s.ke * self.e - s.ki * self.e_int) / rule.b
                inverse_b += w / rule.b
        self.r_prev = r
        self._b_control = 1.0 / inverse_b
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
