"""Baseline: the fixed-gain T-S parallel distributed compensation (15) with LMI gains, no adaptation."""
from __future__ import annotations

import numpy as np

from host.control.base import Command, Measurement, ReferenceFn
from host.control.fuzzy import memberships
from host.control.lmi import pdc_gains
from host.control.nominal_loop import NominalWheelController
from host.control.wheel_model import WheelModel, actuate

# Box of tracking states (integral of speed error m, speed error m/s) over which |u| <= 1 holds.
STATE_BOX = (0.02, 0.1)


def synthesize(robot, cfg):
    """The LMI gains of each rule for the nominal wheel model, state x = (int e_v, e_v)."""
    nominal = WheelModel.nominal(robot)
    rules = len(cfg.fuzzy_centers)
    a = [np.array([[0.0, 1.0], [0.0, nominal.a]])] * rules
    b = [np.array([[0.0], [nominal.b]])] * rules
    gains, p = pdc_gains(a, b, cfg["pdc.decay_rate"], 1.0, STATE_BOX)
    return [tuple(float(v) for v in k.ravel()) for k in gains], p


class PdcController(NominalWheelController):
    name = "pdc"

    def __init__(self, robot, cfg, gains=None):
        super().__init__(robot, cfg)
        self.centers = cfg.fuzzy_centers
        self.gains = gains if gains is not None else synthesize(robot, cfg)[0]
        self.z = [0.0, 0.0, 0.0]

    def reset(self, m: Measurement) -> None:
        super().reset(m)
        self.z = [0.0, 0.0, 0.0]

    def step(self, m: Measurement, reference: ReferenceFn) -> Command:
        v_hat = self.bank.update(m.t_s, m.travel_m, self._model)
        v_ref, factor = self.outer.wheel_speeds(m.pose, reference(m.t_s), m.dt_s, self.saturated)
        wanted = []
        for i in range(3):
            ev = v_hat[i] - v_ref[i]
            if not self.saturated:
                self.z[i] = max(-STATE_BOX[0] * 5, min(STATE_BOX[0] * 5, self.z[i] + ev * m.dt_s))
            h = memberships(v_hat[i] / self.nominal.v_max_m_s, self.centers)
            u = self.nominal.steady_command(v_ref[i])
            for w, (k1, k2) in zip(h, self.gains):
                u += w * (k1 * self.z[i] + k2 * ev)
            wanted.append(u)
        commands, linear, clipped = actuate(wanted, (self.nominal.dead_zone,) * 3)
        saturated = clipped or factor < 1.0
        self.bank.history.add(m.t_s + m.delay_s, tuple(linear))
        self.saturated = saturated
        return Command(self.kin.targets_from_commands(commands), saturated,
                       sum(abs(c) for c in commands), dict(v_hat=v_hat, v_ref=v_ref))
