"""The reference clock: full speed while the robot keeps up, slower as it lags, never faster."""
import math

import pytest

from host.control.base import RefPoint
from host.control.config import load_controller_config
from host.control.governor import ReferenceClock

_LOADED = load_controller_config()
CFG = type(_LOADED)(dict(_LOADED.values, **{"outer.time_scaling": True, "outer.feasible_time_scaling": False}),
                    "test: lag only")


def ref_at(x, vx=0.5):
    return RefPoint(x, 0.0, 0.0, vx, 0.0, 0.0)


def fixed(point):
    return lambda tau: point


def test_a_robot_that_keeps_up_sees_the_clock_unchanged():
    clock = ReferenceClock(CFG)
    for k in range(100):
        t = 0.015 * k
        tau = clock.advance(t)
        clock.observe((0.5 * tau - 0.01, 0.0, 0.0), fixed(ref_at(0.5 * tau)))  # 1 cm behind: within the allowance
        assert tau == pytest.approx(t)


def test_the_clock_slows_with_the_lag_down_to_its_floor_and_no_further():
    allowance, span, floor = CFG["outer.lag_allowance_m"], CFG["outer.lag_span_m"], CFG["outer.min_time_rate"]
    clock = ReferenceClock(CFG)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), fixed(ref_at(allowance + span / 2)))
    assert clock.rate == pytest.approx(1 - (1 - floor) / 2)
    clock.observe((0.0, 0.0, 0.0), fixed(ref_at(allowance + 10 * span)))
    assert clock.rate == pytest.approx(floor)
    tau0 = clock.tau
    assert clock.advance(1.0) == pytest.approx(tau0 + floor * 1.0)
    clock.observe((1.0, 0.0, 0.0), fixed(ref_at(0.5)))  # the robot ahead of its reference: back to full speed
    assert clock.rate == 1.0


def test_the_controller_sees_times_near_now_mapped_near_the_reference_time():
    clock = ReferenceClock(CFG)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), fixed(ref_at(1.0)))
    clock.advance(2.0)
    seen = clock.mapped(lambda tau: ref_at(tau), 2.0)
    assert seen(2.0).x_m == pytest.approx(clock.tau)
    assert seen(2.1).x_m == pytest.approx(clock.tau + 0.1 * clock.rate)
    assert seen(2.1).vx_m_s == pytest.approx(0.5 * clock.rate)


def test_switched_off_the_reference_runs_on_the_measurement_clock():
    values = dict(_LOADED.values, **{"outer.time_scaling": False, "outer.feasible_time_scaling": False})
    clock = ReferenceClock(type(CFG)(values, "test"))
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), fixed(ref_at(5.0)))
    assert clock.advance(3.0) == 3.0
    base = lambda tau: tau  # noqa: E731
    assert clock.mapped(base, 3.0) is base


# Feasibility: the trajectory's wheel speeds against each wheel's top speed.
from host.kinematics import Kinematics  # noqa: E402
from host.robot import load_robot  # noqa: E402

ROBOT = load_robot()
JACOBIAN = Kinematics(ROBOT).body_jacobian
FEASIBLE = type(_LOADED)(dict(_LOADED.values, **{"outer.time_scaling": False, "outer.feasible_time_scaling": True}),
                         "test: feasibility only")


def straight(vx):
    return lambda tau: RefPoint(vx * tau, 0.0, 0.0, vx, 0.0, 0.0)


def test_a_reference_the_wheels_can_give_keeps_the_clock():
    clock = ReferenceClock(FEASIBLE, JACOBIAN, ROBOT.max_wheel_speed_m_s)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), straight(0.3))  # the fastest wheel at 0.3 of 0.76 m/s
    assert clock.rate == 1.0


def test_the_clock_runs_at_the_rate_the_weakest_wheel_allows():
    headroom = FEASIBLE["outer.speed_headroom_fraction"]
    top = 0.4
    clock = ReferenceClock(FEASIBLE, JACOBIAN, ROBOT.max_wheel_speed_m_s)
    clock.advance(0.0)
    # Along x one wheel rolls at the full body speed (docs/kinematics.md): 0.5 m/s against 0.4 x headroom.
    clock.observe((0.0, 0.0, 0.0), straight(0.5), [(top, top)] * 3)
    assert clock.rate == pytest.approx(top * headroom / 0.5)
    assert clock.advance(1.0) == pytest.approx(clock.rate)
    seen = clock.mapped(straight(0.5), 1.0)(1.0)
    # The controller sees a feasible reference: its velocity is the path's at the slowed rate.
    assert seen.vx_m_s == pytest.approx(0.5 * clock.rate)
    assert max(abs(v) for v in JACOBIAN @ [seen.vx_m_s, 0.0, 0.0]) == pytest.approx(top * headroom)


def test_the_rate_falls_at_once_and_recovers_at_its_configured_pace():
    recovery = FEASIBLE["outer.time_rate_recovery_per_s"]
    clock = ReferenceClock(FEASIBLE, JACOBIAN, ROBOT.max_wheel_speed_m_s)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), straight(0.5), [(0.2, 0.2)] * 3)
    low = clock.rate
    assert low < 0.5
    clock.advance(0.05)
    clock.observe((0.0, 0.0, 0.0), straight(0.1), [(0.2, 0.2)] * 3)
    assert clock.rate == pytest.approx(low + recovery * 0.05)


def test_a_reverse_limit_applies_to_a_wheel_turning_backwards():
    clock = ReferenceClock(FEASIBLE, JACOBIAN, ROBOT.max_wheel_speed_m_s)
    clock.advance(0.0)
    speeds = JACOBIAN @ [0.5, 0.0, 0.0]
    weak_reverse = [(1.0, 0.25 if v < 0 else 1.0) for v in speeds]
    clock.observe((0.0, 0.0, 0.0), straight(0.5), weak_reverse)
    need = max(abs(v) / (FEASIBLE["outer.speed_headroom_fraction"] * (1.0 if v >= 0 else 0.25)) for v in speeds)
    assert clock.rate == pytest.approx(max(FEASIBLE["outer.min_time_rate"], 1.0 / need))


def test_the_outer_loop_scales_by_each_wheels_own_limit_as_the_clock_counts_it():
    """One weak wheel at rest does not slow a motion the other two can give: the outer loop and
    the clock judge the same wheel speeds against the same per-wheel, per-direction limits."""
    from host.control.outer_loop import OuterLoop

    outer = OuterLoop(_LOADED, Kinematics(ROBOT), ROBOT.max_wheel_speed_m_s)
    # Along (cos 30, sin 30) wheel 1 (at 30 degrees) does not turn; wheels 2 and 3 turn at +-0.866 v.
    v = 0.6 / math.cos(math.radians(30))
    ref = RefPoint(0.0, 0.0, 0.0, v * math.cos(math.radians(30)), v * math.sin(math.radians(30)), 0.0)
    speeds = JACOBIAN @ [ref.vx_m_s, ref.vy_m_s, 0.0]
    assert abs(speeds[0]) < 1e-9 and max(abs(speeds[1:])) == pytest.approx(0.6)
    strong = 0.6 / FEASIBLE["outer.speed_headroom_fraction"] + 0.01
    limits = [(0.2, 0.2), (strong, strong), (strong, strong)]
    _, factor = outer.wheel_speeds((0.0, 0.0, 0.0), ref, 0.015, False, limits=limits)
    assert factor == 1.0
    clock = ReferenceClock(FEASIBLE, JACOBIAN, ROBOT.max_wheel_speed_m_s)
    clock.advance(0.0)
    clock.observe((0.0, 0.0, 0.0), fixed(ref), limits)
    assert clock.rate == 1.0
    # A weak reverse on the wheel that turns backwards is what scales it.
    backwards = 1 if speeds[1] < 0 else 2
    limits[backwards] = (strong, 0.5)
    _, factor = outer.wheel_speeds((0.0, 0.0, 0.0), ref, 0.015, False, limits=limits)
    assert factor == pytest.approx(0.5 / 0.6)
