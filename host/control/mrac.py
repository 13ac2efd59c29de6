"""Baseline: per-wheel direct model-reference adaptive control (Lyapunov rule, projection) under the same outer loop.

The textbook scalar scheme (Ioannou and Sun, "Robust Adaptive Control", 1996, section 6.2,
direct MRAC of a first-order plant; Astrom and Wittenmark, "Adaptive Control", 2nd ed., ch. 5):
plant dv/dt = a v + b u (a, b unknown, sign of b known), reference model
dv_m/dt = a_m v_m + b_m r, control u = theta_1 r + theta_2 v and, with e = v - v_m,
    dtheta_1/dt = -gamma sgn(b) e r,   dtheta_2/dt = -gamma sgn(b) e v.
Then de/dt = a_m e + b (theta - theta*)' (r, v), and V = e^2/2 + |b|/(2 gamma) |theta - theta*|^2
has dV/dt = a_m e^2 <= 0. Robustness (ch. 8 of the same book, robust adaptive laws): projection onto
a box that holds theta* for every plant in the configured range, and sigma-modification toward
the nominal model's theta, so noise and the link's delay cannot make the estimates drift.
No fuzzy blending, no prediction, no composite term: what sets the FAPC apart is left out.
Written here: python-control and scipy hold no adaptive laws, and the scalar law is a few lines.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from host.control.base import Command, Measurement, ReferenceFn
from host.control.nominal_loop import NominalWheelController
from host.control.wheel_model import WheelModel, actuate


@dataclass(frozen=True)
class MracSettings:
    tau_m_s: float  # reference model: a_m = -1/tau_m, b_m = 1/tau_m (unit static gain)
    gamma: float
    sigma: float  # 1/s, leakage toward the nominal theta
    theta_low: tuple[float, float]
    theta_high: tuple[float, float]


def ideal_theta(a: float, b: float, tau_m_s: float) -> tuple[float, float]:
    """theta* = (b_m / b, (a_m - a) / b): the gains that make the plant the reference model."""
    return (1.0 / tau_m_s) / b, (-1.0 / tau_m_s - a) / b


def theta_box(nominal: WheelModel, tau_m_s: float, b_fractions, a_fractions):
    """The smallest box holding theta* for every b in b_fractions x nominal b and every a in
    a_fractions x nominal a: theta* is monotone in a and 1/b, so its extremes lie at the corners."""
    corners = [ideal_theta(fa * nominal.a, fb * nominal.b, tau_m_s) for fa in a_fractions for fb in b_fractions]
    return (tuple(min(c[k] for c in corners) for k in range(2)), tuple(max(c[k] for c in corners) for k in range(2)))


def settings_from_config(nominal: WheelModel, cfg) -> MracSettings:
    tau = cfg["mrac.time_constant_s"]
    low, high = theta_box(nominal, tau, (cfg["mrac.b_min_fraction"], cfg["mrac.b_max_fraction"]),
                          (cfg["mrac.a_min_fraction"], cfg["mrac.a_max_fraction"]))
    return MracSettings(tau, cfg["mrac.gamma"], cfg["mrac.sigma"], low, high)


class MracWheel:
    """One wheel's reference model, estimates theta = (theta_1, theta_2) and adaptive law."""

    def __init__(self, nominal: WheelModel, s: MracSettings):
        self.s = s
        self.sign_b = math.copysign(1.0, nominal.b)
        self.theta_nominal = ideal_theta(nominal.a, nominal.b, s.tau_m_s)
        self.theta = list(self._project(self.theta_nominal))
        self.v_m = 0.0
        self.e = 0.0

    def _project(self, theta):
        """Projection onto the box: for a box, clipping each component is the orthogonal
        projection, and it only ever moves an estimate back inside."""
        return [min(hi, max(lo, t)) for t, lo, hi in zip(theta, self.s.theta_low, self.s.theta_high)]

    def command(self, r: float, v: float) -> float:
        return self.theta[0] * r + self.theta[1] * v

    def adapt(self, dt: float, v: float, r: float, v_used: float, frozen: bool) -> None:
        """One sample of length dt, under the command made from (r, v_used): the reference model
        advanced exactly over dt with r held, e from the measured speed v, then the law with
        that regressor. Frozen while saturated: the plant's input was then not theta' phi, the
        error equation behind the law does not hold, and adapting would wind the estimates up
        (the textbook's assumption of an unclipped input)."""
        s = self.s
        if dt > 0.0:
            self.v_m = r + (self.v_m - r) * math.exp(-dt / s.tau_m_s)
        self.e = e = v - self.v_m
        if frozen or dt <= 0.0:
            return
        g = s.gamma * self.sign_b * e
        self.theta = self._project([t - dt * (g * p + s.sigma * (t - t0))
                                    for t, p, t0 in zip(self.theta, (r, v_used), self.theta_nominal)])

    def implied_plant(self) -> tuple[float, float]:
        """(a, b) for which the current theta would be theta*."""
        b = (1.0 / self.s.tau_m_s) / self.theta[0]
        return -1.0 / self.s.tau_m_s - b * self.theta[1], b

    def lyapunov(self, v_true: float, a_true: float, b_true: float) -> float:
        """V = e^2/2 + |b|/(2 gamma) |theta - theta*|^2 with the true plant (known in simulation)."""
        star = ideal_theta(a_true, b_true, self.s.tau_m_s)
        e = v_true - self.v_m
        return 0.5 * e * e + abs(b_true) / (2.0 * self.s.gamma) * sum((t - ts) ** 2 for t, ts in zip(self.theta, star))


class MracController(NominalWheelController):
    """The outer loop's wheel speed references are r. A command computed at t_k acts at
    t_k + delay, so the law at a sample uses the (r, v) of the command acting then: the error
    equation relates e to the input the wheel actually had (the plain law, delay-aligned)."""
    name = "mrac"

    def __init__(self, robot, cfg):
        super().__init__(robot, cfg)
        self.settings = settings_from_config(self.nominal, cfg)
        self.wheels = [MracWheel(self.nominal, self.settings) for _ in range(3)]
        self.pending: list[tuple[float, list, list, list]] = []  # (acts at, r, v, clipped), per wheel
        self.acting = None

    def reset(self, m: Measurement) -> None:
        super().reset(m)
        self.wheels = [MracWheel(self.nominal, self.settings) for _ in range(3)]
        self.pending, self.acting = [], None

    def _model(self, i, v):
        """The wheel observers propagate with the plant the estimates imply (b = b_m / theta_1,
        a = a_m - b theta_2): with the nominal model a weak motor's speed would be estimated too
        high between counts, and e, which drives the law, biased toward no adaptation."""
        return self.wheels[i].implied_plant()

    def _advance_acting(self, t_s: float) -> None:
        while self.pending and self.pending[0][0] <= t_s:
            self.acting = self.pending.pop(0)

    def step(self, m: Measurement, reference: ReferenceFn) -> Command:
        v_hat = self.bank.update(m.t_s, m.travel_m, self._model)
        acting = self.acting  # acting at the last sample, so over the start of this one at least
        self._advance_acting(m.t_s)
        if acting is not None:
            _, r_act, v_act, clipped_act = acting
            for i, wheel in enumerate(self.wheels):
                wheel.adapt(m.dt_s, v_hat[i], r_act[i], v_act[i], clipped_act[i])
        v_ref, factor = self.outer.wheel_speeds(m.pose, reference(m.t_s), m.dt_s, self.saturated)
        wanted = [w.command(r, v) for w, r, v in zip(self.wheels, v_ref, v_hat)]
        commands, linear, clipped = actuate(wanted, (self.nominal.dead_zone,) * 3)
        saturated = clipped or factor < 1.0
        self.bank.history.add(m.t_s + m.delay_s, tuple(linear))
        self.pending.append((m.t_s + m.delay_s, list(v_ref), list(v_hat), [abs(c) >= 1.0 for c in commands]))
        self.saturated = saturated
        return Command(self.kin.targets_from_commands(commands), saturated, sum(abs(c) for c in commands),
                       dict(v_hat=v_hat, v_ref=v_ref, theta=[tuple(w.theta) for w in self.wheels]))
