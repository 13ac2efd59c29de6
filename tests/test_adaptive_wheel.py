"""One adaptive wheel loop: the top speed it infers, and adaptation that a saturated command does not mislead."""
import math

import pytest

from host.control.adaptive_wheel import AdaptiveWheel
from host.control.config import load_controller_config
from host.control.fapc import adaptive_settings
from host.control.wheel_model import WheelModel, actuate
from host.robot import load_robot

NOMINAL = WheelModel.nominal(load_robot())
SETTINGS = adaptive_settings(load_controller_config(), NOMINAL)


def test_the_nominal_model_tops_out_at_the_no_load_speed_both_ways():
    forward, reverse = AdaptiveWheel(NOMINAL, SETTINGS).top_speeds()
    assert forward == pytest.approx(NOMINAL.v_max_m_s)
    assert reverse == pytest.approx(NOMINAL.v_max_m_s)


def test_a_weaker_adapted_gain_lowers_the_top_speed_in_proportion():
    wheel = AdaptiveWheel(NOMINAL, SETTINGS)
    for rule in wheel.rules:
        rule.b *= 0.6
    assert wheel.top_speeds()[0] == pytest.approx(0.6 * NOMINAL.v_max_m_s)


def test_while_saturated_the_reference_model_follows_what_the_wheel_can_do():
    """A plant that is exactly the nominal model, asked for more than its top speed: the command
    clips; the modified reference model absorbs the clipped part, so the error stays at the noise
    level and the estimates do not move, where a plain reference model would run away to r."""
    wheel = AdaptiveWheel(NOMINAL, SETTINGS)
    a, b, d = NOMINAL.a, NOMINAL.b, NOMINAL.dead_zone
    v, dt, r = 0.0, 0.015, 1.5 * NOMINAL.v_max_m_s
    worst, saturated = 0.0, False
    for _ in range(200):
        wheel.reference_advance([(dt, wheel.model_input())])  # no link delay: the input acts at once
        wheel.adapt(dt, v, applied if _ else 0.0, wheel.r_prev)
        worst = max(worst, abs(wheel.e))
        wanted = wheel.control(dt, v, r, saturated)
        sent, linear, saturated = actuate([wanted], [wheel.d_hat])
        applied = linear[0]
        wheel.commanded(wanted, applied)
        steady = -b * applied / a
        v = steady + (v - steady) * math.exp(a * dt)
    assert saturated
    assert v == pytest.approx(NOMINAL.v_max_m_s, rel=1e-3)  # the plant at its top speed
    assert worst < 0.02  # m/s; the model's own lag of one step
    assert all(rule.b == pytest.approx(b, rel=0.02) for rule in wheel.rules)
    assert wheel.d_hat == pytest.approx(d, abs=0.01)


def test_with_rules_that_differ_the_top_speed_is_the_models_own_fixed_point():
    """A weak fast-forward rule and a strong slow one: the top speed lies where they blend, and
    the answer must be where the blended model at that speed settles, not a step's overshoot."""
    wheel = AdaptiveWheel(NOMINAL, SETTINGS)
    wheel.rules[-1].b *= 0.35
    forward, _ = wheel.top_speeds()
    a, b = wheel.blended(forward)
    settles = b * (1.0 - wheel.d_hat) / -a
    assert forward < SETTINGS.centers[-1] * NOMINAL.v_max_m_s  # inside the blend: the case at issue
    assert forward == pytest.approx(settles, rel=0.1)


def test_the_controller_feeds_what_saturation_took_away_into_each_reference_model():
    """FAPC asked to go while its wheels stay stalled: the reference models run ahead of the
    measured speed, the error feedback drives the law past the servo's range and the commands clip;
    each clipped wheel's reference-model input is then r less what was taken away (pulled back
    towards 0), so the model follows what the wheel is given rather than run on to r."""
    from host.control.base import Measurement, RefPoint
    from host.control.fapc import Fapc

    fapc = Fapc(load_robot(), load_controller_config())
    fapc.reset(Measurement(0.0, 0.015, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0))
    ahead = lambda t: RefPoint(0.5 * t, 0.0, 0.0, 0.5, 0.0, 0.0)  # noqa: E731
    clipped = []
    for k in range(1, 40):
        fapc.step(Measurement(0.015 * k, 0.015, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0), ahead)
        taken = [w.model_input() - w.r_prev for w in fapc.wheels]
        clipped += [(w.r_prev, d) for w, d in zip(fapc.wheels, taken) if abs(d) > 1e-6]
    assert len(clipped) >= 10, "the stalled wheels' commands never clipped"
    assert all(d * r < 0 for r, d in clipped)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_the_projection_holds_each_gain_estimate_within_its_bounds(direction):
    """A wheel that answers far above (or below) any plausible model for 60 s of excitation: (18)
    alone would carry b_hat past any bound; the projection keeps every rule's b_hat in
    [b_min, b_max] (0.3 and 3 times the nominal b) and each a_hat in [-a_max, 0], and the bound
    is where it ends up."""
    wheel = AdaptiveWheel(NOMINAL, SETTINGS)
    s = SETTINGS
    for _ in range(4000):
        wheel.v_m = 0.3
        wheel.adapt(0.015, 0.3 + direction * 0.5, 0.5, 0.3)
        for rule in wheel.rules:
            assert s.b_min <= rule.b <= s.b_max and -s.a_max <= rule.a <= 0.0
    moved = [rule.b for rule in wheel.rules if rule.b != pytest.approx(NOMINAL.b)]
    assert moved, "the error drove no rule"
    bound = s.b_max if direction > 0 else s.b_min
    assert any(b == pytest.approx(bound) for b in moved), moved
