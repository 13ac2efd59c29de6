"""The wheel observer: its acceleration bias keeps the speed estimate honest when the model is wrong."""
import math
import random

import pytest

from host.control.observer import WheelObserver
from host.control.wheel_model import WheelModel
from host.robot import load_robot

ROBOT = load_robot()
NOMINAL = WheelModel.nominal(ROBOT)
MPC = ROBOT.meters_per_count
DT = 0.015


def _run(observer: WheelObserver, true_gain: float, seconds: float = 12.0, seed: int = 1):
    """A first-order wheel whose gain is `true_gain` times the model's, driven by a slow sine
    (a wheel on a curve), read through a quantised encoder every 15 ms; the observer believes the
    nominal model. Returns, after the first 3 s, the speed errors and the (bias, model error) pairs."""
    rng = random.Random(seed)
    a, b = NOMINAL.a, NOMINAL.b * true_gain
    v = s = 0.0
    phase = rng.random()
    observer.reset(0.0)
    errors, biases = [], []
    for k in range(int(seconds / DT)):
        t = k * DT
        u = 0.35 * math.sin(2 * math.pi * t / 6.0) + 0.05
        observer.predict(DT, NOMINAL.a, NOMINAL.b, u)
        steady = -b * u / a
        e = math.exp(a * DT)
        s += steady * DT + (v - steady) * (e - 1.0) / a
        v = steady + (v - steady) * e
        observer.correct(math.floor(s / MPC + phase) * MPC - phase * MPC, DT)
        if t >= 3.0:
            errors.append(observer.v - v)
            biases.append((observer.w, (b - NOMINAL.b) * u))
    return errors, biases


def _rms(values) -> float:
    return math.sqrt(sum(x * x for x in values) / len(values))


def _slow(values, samples: int = 20) -> list[float]:
    """Moving mean over 0.3 s: the part of an error that the loops and the adaptive laws act on
    (the rest is the encoder's quantisation, which they average away)."""
    return [sum(values[i:i + samples]) / samples for i in range(len(values) - samples + 1)]


@pytest.mark.parametrize("true_gain", [0.6, 1.4])
def test_with_a_wrong_gain_the_bias_state_takes_the_error_out_of_the_speed(true_gain):
    plain, _ = _run(WheelObserver(MPC), true_gain)
    biased, pairs = _run(WheelObserver(MPC, bias_noise_m_s3=1.0), true_gain)
    # Without the bias the estimate leans on the model: a weak wheel is seen faster than it is,
    # by up to a few cm/s for seconds (measured: 1.8 cm/s RMS; with the bias 0.6).
    assert _rms(_slow(biased)) < 0.5 * _rms(_slow(plain))
    bias, model_error = _slow([w for w, _ in pairs]), _slow([m for _, m in pairs])
    assert _rms([x - y for x, y in zip(bias, model_error)]) < 0.5 * _rms(model_error)


def test_with_the_right_model_the_bias_costs_little():
    plain, _ = _run(WheelObserver(MPC), 1.0)
    biased, pairs = _run(WheelObserver(MPC, bias_noise_m_s3=1.0), 1.0)
    assert _rms(_slow(biased)) < 1.5 * _rms(_slow(plain)) + 0.001
    assert _rms(biased) < 1.2 * _rms(plain)
    assert _rms(_slow([w for w, _ in pairs])) < 0.3  # m/s^2, against a model error of 0


def test_a_bias_noise_of_zero_is_the_two_state_filter():
    plain, _ = _run(WheelObserver(MPC), 0.6)
    zero, pairs = _run(WheelObserver(MPC, bias_noise_m_s3=0.0), 0.6)
    assert zero == pytest.approx(plain, abs=1e-12)
    assert all(w == 0.0 for w, _ in pairs)
