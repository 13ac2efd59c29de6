"""The reference clock: full speed while the robot keeps up, slower as it lags, never faster."""
import pytest

from host.control.base import RefPoint
from host.control.config import load_controller_config
from host.control.governor import ReferenceClock

_LOADED = load_controller_config()
CFG = type(_LOADED)(dict(_LOADED.values, **{"outer.time_scaling": True}), "test: on")


def ref_at(x, vx=0.5):
    return RefPoint(x, 0.0, 0.0, vx, 0.0, 0.0)


def test_a_robot_that_keeps_up_sees_the_clock_unchanged():
    clock = ReferenceClock(CFG)
    for k in range(100):
        t = 0.015 * k
        tau = clock.advance(t)
        clock.observe((0.5 * tau - 0.01, 0.0, 0.0), ref_at(0.5 * tau))  # 1 cm behind: within the allowance
        assert tau == pytest.approx(t)


def test_the_clock_slows_with_the_lag_down_to_its_floor_and_no_further():
    allowance, span, floor = CFG["outer.lag_allowance_m"], CFG["outer.lag_span_m"], CFG["outer.min_time_rate"]
    clock = ReferenceClock(CFG)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), ref_at(allowance + span / 2))
    assert clock.rate == pytest.approx(1 - (1 - floor) / 2)
    clock.observe((0.0, 0.0, 0.0), ref_at(allowance + 10 * span))
    assert clock.rate == pytest.approx(floor)
    tau0 = clock.tau
    assert clock.advance(1.0) == pytest.approx(tau0 + floor * 1.0)
    clock.observe((1.0, 0.0, 0.0), ref_at(0.5))  # the robot ahead of its reference: back to full speed
    assert clock.rate == 1.0


def test_the_controller_sees_times_near_now_mapped_near_the_reference_time():
    clock = ReferenceClock(CFG)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), ref_at(1.0))
    clock.advance(2.0)
    seen = clock.mapped(lambda tau: tau, 2.0)
    assert seen(2.0) == pytest.approx(clock.tau)
    assert seen(2.1) == pytest.approx(clock.tau + 0.1 * clock.rate)


def test_switched_off_the_reference_runs_on_the_measurement_clock():
    values = dict(_LOADED.values, **{"outer.time_scaling": False})
    clock = ReferenceClock(type(CFG)(values, "test"))
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), ref_at(5.0))
    assert clock.advance(3.0) == 3.0
    base = lambda tau: tau  # noqa: E731
    assert clock.mapped(base, 3.0) is base
