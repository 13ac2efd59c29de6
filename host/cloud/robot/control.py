"""The controller as the cloud tunes it: PDC gains and FAPC rule estimates taken in, telemetry handed out; O(1) a step.

`CloudTuned(inner, robot, cfg, gains=GainsFetch, adapt=AdaptStream)` behaves as `inner` for the
control session. Each step it reads the latest answers the background threads hold (one
attribute read each, no lock, no I/O):

- gains: once a synthesis for exactly these inputs (the hash matches) has arrived, the PDC's
  gains are replaced by it (a list swap);
- adapt: the FAPC's rule estimates move toward the cloud's by 1 - exp(-dt / blend_s) of the
  difference each sample, inside the projection box of (18); then the sample's telemetry (the
  speed estimates, the command that acted over the last interval, e and the memberships) is
  appended to the stream's bounded queue.

`effective_b` summarises a run: each wheel's blended b at its running speed, robot's and cloud's.
"""
from __future__ import annotations

import math

from host.control.config import ControllerConfig
from host.control.delay import InputHistory
from host.control.fuzzy import memberships
from host.control.wheel_model import WheelModel
from host.kinematics import Kinematics

BLEND_S = 0.5  # time constant of the move toward the cloud's estimates


def cloud_adapted_fapc(robot, cfg):
    """The FAPC with its own adaptive laws (18) off (rates and leakage zero): the cloud's estimates drive it."""
    from host.control.fapc import Fapc

    off = {f"adaptation.{k}": 0.0 for k in ("gamma_a", "gamma_b", "gamma_d", "leakage")}
    return Fapc(robot, ControllerConfig({**cfg.values, **off}, f"{cfg.source} (adaptation on the cloud)"))


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class CloudTuned:
    def __init__(self, inner, robot, cfg, gains=None, adapt=None, blend_s: float = BLEND_S):
        self.inner, self.name = inner, inner.name
        self.gains_source, self.adapt, self.blend_s = gains, adapt, blend_s
        self.nominal = WheelModel.nominal(robot)
        self.centers = cfg.fuzzy_centers
        self.kinematics = Kinematics(robot)
        self.sent = InputHistory(64)          # the commands as sent (beyond psi), when each acts
        self.t_prev: float | None = None
        self.seq = 0
        self.gains_from_cloud_at_s: float | None = None
        self.estimates_version: int | None = None
        self.blend_steps = 0

    def reset(self, m) -> None:
        self.inner.reset(m)
        self.t_prev = m.t_s

    def shift_travel(self, travel_m) -> None:
        self.inner.shift_travel(travel_m)

    def step(self, m, reference):
        if self.gains_source is not None and self.gains_from_cloud_at_s is None:
            answer = self.gains_source.result
            if answer is not None:
                self.inner.gains = answer.gains
                self.gains_from_cloud_at_s = m.t_s
        if self.adapt is not None:
            estimates = self.adapt.latest
            if estimates is not None:
                self._blend(estimates, m.dt_s)
        command = self.inner.step(m, reference)
        if self.adapt is not None:
            self._tap(m, command)
        return command

    def _blend(self, est, dt: float) -> None:
        k = 1.0 - math.exp(-max(dt, 0.0) / self.blend_s)
        self.estimates_version = est.version
        self.blend_steps += 1
        for wheel, a_c, b_c, d_c in zip(self.inner.wheels, est.a, est.b, est.dead_zone):
            s = wheel.s
            for rule, a, b in zip(wheel.rules, a_c, b_c):
                rule.a = _clamp(rule.a + k * (a - rule.a), -s.a_max, 0.0)
                rule.b = _clamp(rule.b + k * (b - rule.b), s.b_min, s.b_max)
            wheel.d_hat = _clamp(wheel.d_hat + k * (d_c - wheel.d_hat), 0.0, s.d_max)

    def _tap(self, m, command) -> None:
        t0, t1 = self.t_prev, m.t_s
        dt = t1 - t0
        u_mean, s_mean = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        if dt > 0:
            for a, b, values in self.sent.segments(t0, t1):
                w = (b - a) / dt
                for i in range(3):
                    u = values[i]
                    u_mean[i] += w * u
                    s_mean[i] += w * (1.0 if u > 0 else -1.0 if u < 0 else 0.0)
        v_hat = command.info["v_hat"]
        v_max = self.nominal.v_max_m_s
        h = tuple(tuple(memberships(v / v_max, self.centers)) for v in v_hat)
        self.adapt.offer((self.seq, t1, tuple(v_hat), tuple(u_mean), tuple(s_mean),
                          tuple(command.info["e"]), h))
        self.sent.add(t1 + m.delay_s, self.kinematics.commands_from_targets(command.targets))
        self.t_prev = t1
        self.seq += 1


def effective_b(controller, cfg, speeds, stream, started_s) -> dict:
    """b of each wheel's blended model at its median running speed, over nominal: the robot's, and the cloud's in time."""
    inner = getattr(controller, "inner", controller)
    nominal = getattr(inner, "nominal", None)
    if nominal is None:
        return None
    typical = []
    for i in range(3):
        running = sorted(abs(v[i]) for v in speeds if abs(v[i]) > 0.05)
        typical.append(running[len(running) // 2] if running else 0.0)
    h = [memberships(v / nominal.v_max_m_s, cfg.fuzzy_centers) for v in typical]

    def ratio(b_rules):
        return [round(sum(w * b for w, b in zip(hi, bi)) / nominal.b, 3) for hi, bi in zip(h, b_rules)]

    out = {"speed_m_s": [round(v, 3) for v in typical],
           "robot": ratio([[r.b for r in w.rules] for w in inner.wheels]) if hasattr(inner, "wheels") else None}
    if stream is not None:
        out["cloud_history"] = [[round(e.received_s - started_s, 2), e.version, ratio(e.b)] for e in stream.history
                                if e.version > 0]
    return out
