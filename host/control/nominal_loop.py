"""What the fixed-model baselines (PID, PDC) share: nominal wheel model, observers, outer loop."""
from __future__ import annotations

from host.control.base import Measurement
from host.control.fapc import V_LIMIT_FRACTION
from host.control.outer_loop import OuterLoop
from host.control.wheel_bank import WheelBank
from host.control.wheel_model import WheelModel
from host.kinematics import Kinematics


class NominalWheelController:
    """Observers run on the nominal model; the same outer loop as the FAPC, without prediction."""

    def __init__(self, robot, cfg):
        self.kin = Kinematics(robot)
        self.nominal = WheelModel.nominal(robot)
        self.bank = WheelBank(robot.meters_per_count, self.kin.body_jacobian_inverse)
        self.outer = OuterLoop(cfg, self.kin, V_LIMIT_FRACTION * self.nominal.v_max_m_s)
        self.saturated = False

    def shift_travel(self, travel_m) -> None:
        """The measured travel moves by travel_m from now on (a corrected encoder zero)."""
        self.bank.shift(travel_m)

    def _model(self, i, v):
        return self.nominal.a, self.nominal.b

    def reset(self, m: Measurement) -> None:
        self.bank.reset(m.t_s, m.travel_m)
        self.outer.reset()
