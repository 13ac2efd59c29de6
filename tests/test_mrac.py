"""The MRAC baseline: projection, convergence against a 40 % gain error, the Lyapunov function, the emulator."""
import math

import pytest

from host.control.config import ControllerConfigError, config_from_dict, load_controller_config
from host.control.controllers import CONTROLLER_NAMES, make_controller
from host.control.mrac import MracController, MracSettings, MracWheel, ideal_theta, settings_from_config
from host.control.wheel_model import WheelModel
from host.eval.runner import run_case
from host.robot import load_robot

ROBOT = load_robot()
CFG = load_controller_config()
NOMINAL = WheelModel.nominal(ROBOT)
WEAK_B = 0.6 * NOMINAL.b  # a motor 40 % weaker than the model


def _reference(t: float) -> float:
    """Two tones and an offset (m/s): rich enough to excite both parameters, within the motor's range."""
    return 0.15 + 0.15 * math.sin(2.0 * t) + 0.08 * math.sin(5.3 * t)


def _simulate(wheel: MracWheel, a: float, b: float, dt: float, duration_s: float, on_step=None) -> list[float]:
    """One linear wheel dv/dt = a v + b u, the command held over each sample (solved exactly), and
    the law given the (r, v) its command was made from. Returns e at every sample."""
    v, errors = 0.0, []
    for k in range(int(round(duration_s / dt))):
        r = _reference(k * dt)
        u = wheel.command(r, v)
        v_used = v
        v_ss = -b * u / a
        v = v_ss + (v - v_ss) * math.exp(a * dt)
        wheel.adapt(dt, v, r, v_used, False)
        errors.append(wheel.e)
        if on_step:
            on_step(wheel, v)
    return errors


def _rms(values) -> float:
    return math.sqrt(sum(x * x for x in values) / len(values))


def _settings(**changes) -> MracSettings:
    s = settings_from_config(NOMINAL, CFG)
    return MracSettings(**{**s.__dict__, **changes})


def test_the_box_holds_theta_star_of_every_admitted_plant_and_projection_keeps_theta_in_it():
    s = _settings(gamma=1e4, sigma=0.0)
    for fa in (0.3, 1.0, 3.0):
        for fb in (0.3, 1.0, 3.0):
            star = ideal_theta(fa * NOMINAL.a, fb * NOMINAL.b, s.tau_m_s)
            assert all(lo - 1e-9 <= t <= hi + 1e-9 for t, lo, hi in zip(star, s.theta_low, s.theta_high))
    wheel = MracWheel(NOMINAL, s)
    seen = []
    # A plant far outside the admitted range (gain 0.05 x nominal) and a huge gamma push theta
    # against the bounds; every estimate stays inside, and some reach a bound.
    _simulate(wheel, NOMINAL.a, 0.05 * NOMINAL.b, 0.015, 5.0, on_step=lambda w, v: seen.append(tuple(w.theta)))
    for theta in seen:
        assert all(lo <= t <= hi for t, lo, hi in zip(theta, s.theta_low, s.theta_high))
    assert any(math.isclose(t[0], s.theta_high[0]) or math.isclose(t[1], s.theta_high[1])
               or math.isclose(t[1], s.theta_low[1]) for t in seen)


def test_against_a_wheel_40_percent_weaker_the_adaptation_shrinks_the_model_error():
    """At the loop's 15 ms sample with the configured gamma, tau_m and sigma. Measured: e's RMS
    falls from 0.039 m/s over the first 2 s to 0.012 over the last 2 of 40 s (0.005 with
    sigma = 0), and the static gain theta_1 + theta_2 goes from the nominal 1.26 to 1.93 of the
    weak motor's 2.09. theta itself does not reach theta* = (4.19, -2.09) (it ends near
    (2.87, -0.94)): tones well below 1/tau_m excite the sum far more than the difference, the
    textbook's point that e -> 0 needs no persistent excitation but theta -> theta* does."""
    wheel = MracWheel(NOMINAL, settings_from_config(NOMINAL, CFG))
    errors = _simulate(wheel, NOMINAL.a, WEAK_B, 0.015, 40.0)
    first, last = _rms(errors[:133]), _rms(errors[-133:])
    assert last < 0.4 * first
    star = sum(ideal_theta(NOMINAL.a, WEAK_B, wheel.s.tau_m_s))
    nominal = sum(ideal_theta(NOMINAL.a, NOMINAL.b, wheel.s.tau_m_s))
    assert abs(sum(wheel.theta) - star) < 0.25 * abs(nominal - star)


def test_without_noise_or_saturation_the_lyapunov_function_does_not_increase():
    """dV/dt = a_m e^2 <= 0 in continuous time; at a 1 ms step V never rose by more than 1e-9 of
    its start (measured: it never rose; 0.524 to 0.437 over 10 s)."""
    wheel = MracWheel(NOMINAL, _settings(sigma=0.0))
    values = []
    _simulate(wheel, NOMINAL.a, WEAK_B, 0.001, 10.0,
              on_step=lambda w, v: values.append(w.lyapunov(v, NOMINAL.a, WEAK_B)))
    assert max(b - a for a, b in zip(values, values[1:])) <= 1e-9 * values[0]
    assert values[-1] < 0.9 * values[0]


def test_on_the_emulator_mrac_tracks_the_ellipse_under_a_weak_motor():
    """Measured on seed 1 (open floor): mrac 1.09 cm RMS, the open loop 24.9 cm (the PID 1.15,
    FAPC 0.46)."""
    mrac, _, controller = run_case("mrac", "ellipse", "gain-40%", ROBOT, CFG, seed=1)
    open_loop, _, _ = run_case("open", "ellipse", "gain-40%", ROBOT, CFG, seed=1)
    assert isinstance(controller, MracController)
    assert mrac["rms_xtrack_cm"] < 0.1 * open_loop["rms_xtrack_cm"]
    assert mrac["rms_xtrack_cm"] < 1.5


def test_under_a_stronger_motor_and_60_ms_each_way_the_adaptation_keeps_the_loop():
    """The gamma of the config against the link's delay (measured on seed 1, open floor, under
    no-slip+40%: 1.22 cm RMS at gamma 20, 5.7 at 30, 31 at 40 with the wheels saturated)."""
    metrics, _, _ = run_case("mrac", "ellipse", "no-slip+40%", ROBOT, CFG, seed=1)
    assert metrics["rms_xtrack_cm"] < 3.0
    assert metrics["saturated"] < 50


def test_mrac_is_selectable_by_name_and_its_config_is_range_checked():
    assert "mrac" in CONTROLLER_NAMES
    assert isinstance(make_controller("mrac", ROBOT, CFG), MracController)
    data = {}
    for key, value in CFG.values.items():
        table, name = key.split(".", 1)
        data.setdefault(table, {})[name] = value
    data["mrac"]["gamma"] = -1.0
    with pytest.raises(ControllerConfigError, match="mrac.gamma"):
        config_from_dict(data, "controller.toml")
