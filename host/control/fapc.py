"""The fuzzy adaptive predictive controller (FAPC): outer kinematic loop over three adaptive wheel loops.

One step at sample t_k (docs/control.md maps each line to the paper):
 1. observers: wheel speeds at t_k from the quantised travel, with the adapted model, and the
    acceleration bias that model leaves (its prediction error);
 2. per wheel: reference model (13) to t_k, its inputs taken from when their commands act;
    adaptive laws (18) with the command acting at t_k, driven by e and that bias (composite);
 3. prediction: wheel speeds and pose at t_k + H, H the measured sample-to-actuation delay,
    through the adapted model and the commands already on their way; the reference is taken
    at t_k + H as well;
 4. outer loop: pose error and feedforward at t_k + H -> wheel speed references;
 5. per wheel: control law (19) on the predicted speed, dead-zone compensation psi(u),
    saturation with anti-windup; servo targets.
"""
from __future__ import annotations

from host.control.adaptive_wheel import AdaptiveSettings, AdaptiveWheel
from host.control.base import Command, Measurement, ReferenceFn, to_map
from host.control.delay import InputHistory
from host.control.lyapunov import lyapunov_p
from host.control.outer_loop import OuterLoop
from host.control.wheel_bank import WheelBank
from host.control.wheel_model import WheelModel, actuate
from host.kinematics import Kinematics

V_LIMIT_FRACTION = 0.95  # of the nominal no-load speed: headroom for the feedback terms
TOP_SPEED_EVERY = 8  # samples (0.12 s) between fresh top speeds of the adapted models


def adaptive_settings(cfg, nominal: WheelModel) -> AdaptiveSettings:
    tau_m = cfg["reference.time_constant_s"]
    p = float(lyapunov_p([[-1.0 / tau_m]], [[cfg["lyapunov.q"]]])[0, 0])
    return AdaptiveSettings(
        tau_m_s=tau_m, p=p, gamma_a=cfg["adaptation.gamma_a"], gamma_b=cfg["adaptation.gamma_b"],
        gamma_d=cfg["adaptation.gamma_d"], b_min=cfg["adaptation.b_min_fraction"] * nominal.b,
        b_max=cfg["adaptation.b_max_fraction"] * nominal.b, a_max=cfg["adaptation.a_max_fraction"] * abs(nominal.a),
        d_max=cfg["adaptation.dead_zone_max_steps"] / nominal.span_steps, ke=cfg["feedback.ke"], ki=cfg["feedback.ki"],
        min_excitation=cfg["adaptation.min_excitation_fraction"], centers=cfg.fuzzy_centers,
        leakage=cfg["adaptation.leakage"], error_dead_band=cfg["adaptation.error_dead_band_m_s"],
        residual_weight=cfg["adaptation.residual_weight_s"] * p)


class Fapc:
    name = "fapc"

    def __init__(self, robot, cfg, predict: bool = True, adapt: bool = True):
        self.robot = robot
        self.kin = Kinematics(robot)
        self.nominal = WheelModel.nominal(robot)
        self.settings = adaptive_settings(cfg, self.nominal)
        if not adapt:
            self.settings = AdaptiveSettings(**{**self.settings.__dict__, "gamma_a": 0.0, "gamma_b": 0.0,
                                                "gamma_d": 0.0})
        self.wheels = [AdaptiveWheel(self.nominal, self.settings) for _ in range(3)]
        self.bank = WheelBank(robot.meters_per_count, self.kin.body_jacobian_inverse,
                              learn_noise_s=cfg["estimation.learn_noise_s"],
                              bias_noise_m_s3=cfg["estimation.bias_noise_m_s3"])
        self.outer = OuterLoop(cfg, self.kin, V_LIMIT_FRACTION * self.nominal.v_max_m_s)
        self.predict = predict and cfg["prediction.enabled"]
        self.saturated = False
        self._steps = 0
        self._limits = [wheel.top_speeds() for wheel in self.wheels]
        self.model_inputs = InputHistory()  # each wheel's reference-model input, when it acts

    def shift_travel(self, travel_m) -> None:
        """The measured travel moves by travel_m from now on (a corrected encoder zero)."""
        self.bank.shift(travel_m)

    def _model(self, i: int, v: float):
        return self.wheels[i].blended(v)

    def reset(self, m: Measurement) -> None:
        self.bank.reset(m.t_s, m.travel_m, m.pose)
        self.outer.reset()

    def step(self, m: Measurement, reference: ReferenceFn) -> Command:
        # The reference models go over the same interval as the observers, from their last sample.
        pieces = [(t1 - t0, r) for t0, t1, r in self.model_inputs.segments(self.bank.t_prev, m.t_s) if t1 > t0]
        v_hat = self.bank.update(m.t_s, m.travel_m, self._model)
        applied = self.bank.history.at(m.t_s)
        acting = self.model_inputs.at(m.t_s)
        for i, wheel in enumerate(self.wheels):
            wheel.reference_advance([(dt, r[i]) for dt, r in pieces])
            wheel.adapt(m.dt_s, v_hat[i], applied[i], acting[i], self.bank.observers[i].w)
        # Saturation handling: the twist is scaled so that each wheel stays within what it can give
        # as adapted, so it keeps its direction; the reference's clock slows to the same limits.
        # The estimates move over seconds: their top speeds are worked out every few samples.
        if self._steps % TOP_SPEED_EVERY == 0:
            self._limits = [wheel.top_speeds() for wheel in self.wheels]
        self._steps += 1
        limits = self._limits
        caps = [tuple(V_LIMIT_FRACTION * min(self.nominal.v_max_m_s, top) for top in pair) for pair in limits]
        horizon = m.delay_s if self.predict else 0.0
        v_pred, pose_pred = self.bank.predict(m.t_s, horizon, self.bank.pose, self._model)
        pose_pred = to_map(m.correction, pose_pred)
        ref = reference(m.t_s + horizon)
        # The wheels follow the reference model with its time constant: feed the trajectory's
        # velocity forward that much ahead, so the model's output is on time.
        ahead = reference(m.t_s + horizon + self.settings.tau_m_s) if self.predict else ref
        v_ref, factor = self.outer.wheel_speeds(pose_pred, ref, m.dt_s, self.saturated, ahead, caps)
        wanted = [wheel.control(m.dt_s, v_pred[i], v_ref[i], self.saturated) for i, wheel in enumerate(self.wheels)]
        commands, linear, clipped = actuate(wanted, [wheel.d_hat for wheel in self.wheels])
        saturated = clipped or factor < 1.0
        for wheel, u, lin in zip(self.wheels, wanted, linear):
            wheel.commanded(u, lin)
        self.bank.history.add(m.t_s + m.delay_s, tuple(linear))
        self.model_inputs.add(m.t_s + m.delay_s, tuple(wheel.model_input() for wheel in self.wheels))
        self.saturated = saturated
        targets = self.kin.targets_from_commands(commands)
        info = dict(v_hat=v_hat, v_ref=v_ref, v_pred=v_pred, e=[w.e for w in self.wheels],
                    b_hat=[[r.b for r in w.rules] for w in self.wheels], a_hat=[[r.a for r in w.rules] for w in self.wheels],
                    d_hat=[w.d_hat for w in self.wheels], horizon_s=horizon, pose_pred=pose_pred,
                    wheel_limits_m_s=limits)
        return Command(targets, saturated, sum(abs(c) for c in commands), info)
