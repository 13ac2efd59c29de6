"""Kiwi-drive kinematics against the paper's equations, the servo map and odometry."""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.kinematics import Kinematics, Odometry, Pose, count_delta
from host.robot import load_robot, robot_from_dict

ROBOT = load_robot()
KIN = Kinematics(ROBOT)
L_M = ROBOT.wheels.center_distance_m
VMAX_M_S = ROBOT.max_wheel_speed_m_s
NEUTRAL = ROBOT.servo.neutral
DEAD_ZONE = ROBOT.motor.dead_zone_steps
FAST = settings(max_examples=150, deadline=None)

speeds_m_s = st.floats(-3.0, 3.0, allow_nan=False)
yaw_rates_rad_s = st.floats(-15.0, 15.0, allow_nan=False)


def _robot_with(**changes):
    data = ROBOT.to_dict()
    for dotted, value in changes.items():
        table, key = dotted.split("__")
        data[table][key] = value
    return robot_from_dict(data)


def _rotation(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ---- the Jacobian against the paper ----------------------------------------------------------

def test_the_config_has_the_papers_wheel_angles():
    assert ROBOT.wheels.angles_deg == (30.0, 270.0, 150.0)


@pytest.mark.parametrize("heading_deg", [0.0, 10.0, 30.0, 45.0, 90.0, 135.0, -60.0, 180.0, 271.0])
def test_jacobian_is_the_papers_equations_2_to_4(heading_deg):
    theta, phi = math.radians(30.0), math.radians(heading_deg)
    paper = np.array([
        [-math.sin(theta + phi), math.cos(theta + phi), L_M],   # (2)
        [math.cos(phi), math.sin(phi), L_M],                    # (3)
        [-math.sin(theta - phi), -math.cos(theta - phi), L_M],  # (4)
    ])
    np.testing.assert_allclose(KIN.jacobian(phi), paper, atol=1e-12)


def test_body_jacobian_is_the_world_jacobian_at_zero_heading():
    np.testing.assert_allclose(KIN.jacobian(), KIN.body_jacobian)
    np.testing.assert_allclose(KIN.body_jacobian, [[-0.5, math.sqrt(3) / 2, L_M], [1.0, 0.0, L_M],
                                                   [-0.5, -math.sqrt(3) / 2, L_M]], atol=1e-12)
    assert abs(np.linalg.det(KIN.body_jacobian)) == pytest.approx(3 * math.sqrt(3) / 2 * L_M)


@given(speeds_m_s, speeds_m_s, yaw_rates_rad_s, st.floats(-7.0, 7.0))
@FAST
def test_world_twist_is_the_body_twist_rotated(xdot, ydot, phidot, phi):
    body = _rotation(phi).T @ [xdot, ydot, phidot]
    np.testing.assert_allclose(KIN.wheel_speeds_from_world_twist(xdot, ydot, phidot, phi),
                               KIN.wheel_speeds_from_body_twist(*body), atol=1e-9)
    np.testing.assert_allclose(KIN.wheel_speeds_from_world_twist(xdot, ydot, phidot, phi),
                               KIN.jacobian(phi) @ [xdot, ydot, phidot], atol=1e-9)


# ---- the paper's special cases (5)-(8), body frame -------------------------------------------

@pytest.mark.parametrize("ydot", [0.1, -0.37, 0.5])
def test_case_5_pure_y_motion(ydot):
    v1, v2, v3 = KIN.wheel_speeds_from_body_twist(0.0, ydot, 0.0)
    assert v1 == pytest.approx(-v3)
    assert v2 == pytest.approx(0.0, abs=1e-12)
    assert v1 == pytest.approx(math.sqrt(3) / 2 * ydot)


@pytest.mark.parametrize("xdot", [0.1, -0.37, 0.5])
def test_case_6_pure_x_motion_is_v1_equals_v3_equals_minus_half_v2(xdot):
    v1, v2, v3 = KIN.wheel_speeds_from_body_twist(xdot, 0.0, 0.0)
    assert v1 == pytest.approx(v3)
    assert v1 == pytest.approx(-v2 / 2)  # the model
    assert v2 == pytest.approx(xdot)
    assert v1 != pytest.approx(-2 * v2)  # the paper's (6) "V1 = V3 = -2 V2" does not hold


@given(speeds_m_s, speeds_m_s)
@FAST
def test_case_7_any_translation_sums_to_zero(xdot, ydot):
    assert sum(KIN.wheel_speeds_from_body_twist(xdot, ydot, 0.0)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("phidot", [0.5, -1.0, 2.5])
def test_case_8_pure_rotation(phidot):
    np.testing.assert_allclose(KIN.wheel_speeds_from_body_twist(0.0, 0.0, phidot), [L_M * phidot] * 3)


# ---- inverse kinematics ----------------------------------------------------------------------

@pytest.mark.parametrize("heading_deg", [0.0, 37.0, -120.0, 200.0])
def test_inverse_times_forward_is_identity(heading_deg):
    np.testing.assert_allclose(KIN.body_jacobian_inverse @ KIN.body_jacobian, np.eye(3), atol=1e-12)
    phi = math.radians(heading_deg)
    for twist in np.eye(3):
        wheel_speeds = KIN.wheel_speeds_from_world_twist(*twist, phi)
        np.testing.assert_allclose(KIN.world_twist_from_wheel_speeds(wheel_speeds, phi), twist, atol=1e-12)
        body = KIN.wheel_speeds_from_body_twist(*twist)
        np.testing.assert_allclose(KIN.body_twist_from_wheel_speeds(body), twist, atol=1e-12)


def test_non_finite_input_is_refused():
    with pytest.raises(ValueError):
        KIN.wheel_speeds_from_body_twist(math.nan, 0.0, 0.0)
    with pytest.raises(ValueError):
        KIN.body_twist_from_wheel_speeds([0.0, 1.0])
    with pytest.raises(ValueError):
        KIN.wheel_speeds_from_world_twist(0.1, 0.0, 0.0, math.inf)


# ---- saturation ------------------------------------------------------------------------------

@given(speeds_m_s, speeds_m_s, yaw_rates_rad_s, st.none() | st.floats(0.05, 1.0))
@FAST
def test_saturation_keeps_the_direction_of_motion(vx, vy, wz, limit):
    wanted = np.array([vx, vy, wz])
    scaled, factor = KIN.saturate(KIN.wheel_speeds_from_body_twist(vx, vy, wz), limit)
    bound = VMAX_M_S if limit is None else limit
    assert 0.0 < factor <= 1.0
    assert np.max(np.abs(scaled)) <= bound * (1 + 1e-12)
    achieved = KIN.body_twist_from_wheel_speeds(scaled)
    np.testing.assert_allclose(achieved, factor * wanted, atol=1e-9)  # parallel, same sense
    if np.max(np.abs(KIN.wheel_speeds_from_body_twist(vx, vy, wz))) <= bound:
        assert factor == 1.0
    else:
        assert np.max(np.abs(scaled)) == pytest.approx(bound)


def test_saturation_of_standstill():
    scaled, factor = KIN.saturate([0.0, 0.0, 0.0])
    assert factor == 1.0 and not scaled.any()


# ---- servo targets ---------------------------------------------------------------------------

def test_neutral_is_zero_speed_and_back():
    assert KIN.targets_from_wheel_speeds([0.0, 0.0, 0.0]) == (NEUTRAL,) * 3
    assert not KIN.wheel_speeds_from_targets([NEUTRAL] * 3).any()


def test_target_map_is_monotonic_with_a_dead_zone():
    speeds = [KIN.wheel_speeds_from_targets([t, NEUTRAL, NEUTRAL])[0] for t in range(255)]
    assert all(b >= a for a, b in zip(speeds, speeds[1:]))
    for target, speed in enumerate(speeds):
        if abs(target - NEUTRAL) <= DEAD_ZONE:
            assert speed == 0.0, target
        else:
            assert math.copysign(1, speed) == math.copysign(1, target - NEUTRAL), target
    # counter-clockwise (positive) above neutral, faster towards 254; clockwise below, faster towards 0
    assert speeds[254] == pytest.approx(VMAX_M_S) and speeds[0] == pytest.approx(-VMAX_M_S)
    step = VMAX_M_S / (127 - DEAD_ZONE)
    assert speeds[NEUTRAL + DEAD_ZONE + 1] == pytest.approx(step)
    assert speeds[NEUTRAL - DEAD_ZONE - 1] == pytest.approx(-step)


def test_inverse_map_compensates_the_dead_zone():
    step = VMAX_M_S / (127 - DEAD_ZONE)
    assert KIN.targets_from_wheel_speeds([step, -step, 0.49 * step]) == (
        NEUTRAL + DEAD_ZONE + 1, NEUTRAL - DEAD_ZONE - 1, NEUTRAL)
    assert KIN.targets_from_wheel_speeds([0.51 * step, -0.51 * step, -0.49 * step]) == (
        NEUTRAL + DEAD_ZONE + 1, NEUTRAL - DEAD_ZONE - 1, NEUTRAL)
    assert KIN.targets_from_wheel_speeds([VMAX_M_S, -VMAX_M_S, 10.0]) == (254, 0, 254)


def test_the_dead_zone_can_be_overridden():
    step_without_zone = VMAX_M_S / 127
    assert KIN.targets_from_wheel_speeds([step_without_zone] * 3, dead_zone_steps=0) == (NEUTRAL + 1,) * 3
    assert KIN.targets_from_wheel_speeds([0.3, -0.3, 0.0], dead_zone_steps=20)[0] > \
        KIN.targets_from_wheel_speeds([0.3, -0.3, 0.0], dead_zone_steps=0)[0]
    assert KIN.wheel_speeds_from_targets([NEUTRAL + 10] * 3, dead_zone_steps=10).tolist() == [0.0] * 3
    with pytest.raises(ValueError):
        KIN.targets_from_wheel_speeds([0.1] * 3, dead_zone_steps=127)


def test_wheel_direction_flips_the_target():
    flipped = Kinematics(_robot_with(wheels__direction=[1, -1, 1]))
    targets = flipped.targets_from_wheel_speeds([0.3, 0.3, -0.3])
    assert targets[0] > NEUTRAL and targets[1] < NEUTRAL and targets[2] < NEUTRAL
    assert targets[1] == 2 * NEUTRAL - targets[0]
    np.testing.assert_allclose(flipped.wheel_speeds_from_targets(targets), KIN.wheel_speeds_from_targets(
        KIN.targets_from_wheel_speeds([0.3, 0.3, -0.3])))


def test_targets_out_of_range_are_refused():
    with pytest.raises(ValueError):
        KIN.wheel_speeds_from_targets([255, NEUTRAL, NEUTRAL])
    with pytest.raises(ValueError):
        KIN.wheel_speeds_from_targets([NEUTRAL, NEUTRAL])


outside_dead_zone = st.one_of(st.integers(0, NEUTRAL - DEAD_ZONE - 1), st.integers(NEUTRAL + DEAD_ZONE + 1, 254))


@given(st.tuples(outside_dead_zone, outside_dead_zone, outside_dead_zone))
@FAST
def test_targets_to_speeds_to_targets_round_trip(targets):
    back = KIN.targets_from_wheel_speeds(KIN.wheel_speeds_from_targets(targets))
    assert all(abs(a - b) <= 1 for a, b in zip(back, targets)), (targets, back)


@given(st.tuples(*[st.floats(-VMAX_M_S, VMAX_M_S)] * 3))
@FAST
def test_speeds_to_targets_to_speeds_within_half_a_step(speeds):
    step = VMAX_M_S / (127 - DEAD_ZONE)
    back = KIN.wheel_speeds_from_targets(KIN.targets_from_wheel_speeds(speeds))
    assert np.max(np.abs(back - np.array(speeds))) <= step / 2 * (1 + 1e-9)


# ---- one servo-target formula for `kiwi wheels` and the controllers -------------------------

def _old_controller_targets(commands, robot):
    """host/control/wheel_model.targets_from_commands as it was before the two formulas became
    one: the controllers' targets on the project's robot must stay bit-identical to it."""
    span = min(robot.servo.max_target - robot.servo.neutral, robot.servo.neutral - robot.servo.min_target)
    out = []
    for u, d in zip(commands, robot.wheels.direction):
        u = max(-1.0, min(1.0, u)) * d
        out.append(int(max(0, min(2 * span, round(robot.servo.neutral + u * span)))))
    return tuple(out)


commands_u = st.floats(-1.5, 1.5, allow_nan=False)


@given(st.tuples(commands_u, commands_u, commands_u), st.sampled_from([(1, 1, 1), (1, -1, 1), (-1, -1, 1)]))
@settings(max_examples=400, deadline=None)
def test_the_one_formula_gives_the_controllers_targets_of_before_on_the_project_robot(commands, direction):
    robot = _robot_with(wheels__direction=list(direction))
    assert Kinematics(robot).targets_from_commands(commands) == _old_controller_targets(commands, robot)


@st.composite
def robot_descriptions(draw):
    """Random valid descriptions of the servo and motor: neutral anywhere, one span both ways,
    any dead zone below it, any wiring, any motor."""
    neutral = draw(st.integers(1, 253))
    span = draw(st.integers(1, min(neutral, 254 - neutral)))
    data = ROBOT.to_dict()
    data["servo"].update(neutral=neutral, min_target=neutral - span, max_target=neutral + span)
    data["motor"].update(dead_zone_steps=draw(st.integers(0, min(span - 1, 100))),
                         no_load_rpm=draw(st.floats(10.0, 500.0)), time_constant_s=draw(st.floats(0.01, 1.0)))
    data["wheels"]["direction"] = [draw(st.sampled_from([1, -1])) for _ in range(3)]
    return robot_from_dict(data)


def _near_half_step(x: float) -> bool:
    return abs((x % 1.0) - 0.5) < 1e-6


@given(robot_descriptions(), st.floats(-1.2, 1.2, allow_nan=False), st.integers(0, 2))
@settings(max_examples=400, deadline=None)
def test_kiwi_wheels_and_the_controllers_give_one_target_for_one_wheel_speed(robot, fraction, wheel):
    """`kiwi wheels` (Kinematics.targets_from_wheel_speeds) and a controller holding that speed
    through the nominal model (the open-loop baseline: steady command, psi(u), clipped) reach
    the target through the one formula, Kinematics.targets_from_commands, and agree on it:
    exactly, but for the open-loop map's rest band (below half a step beyond the dead zone it
    sends neutral, psi(u) the dead zone's edge: both stand still) and for a float's last bits
    at a half step."""
    from host.control.wheel_model import WheelModel, compensate_dead_zone

    kin, nominal = Kinematics(robot), WheelModel.nominal(robot)
    assert (nominal.span_steps, nominal.neutral) == (kin.span_steps, robot.servo.neutral)
    assert nominal.dead_zone == robot.motor.dead_zone_steps / kin.span_steps
    speeds = [0.0, 0.0, 0.0]
    speeds[wheel] = fraction * robot.max_wheel_speed_m_s
    wheels_target = kin.targets_from_wheel_speeds(speeds)
    assert wheels_target == kin.targets_from_commands(kin.commands_from_wheel_speeds(speeds))
    u = [max(-1.0, min(1.0, compensate_dead_zone(nominal.steady_command(v), nominal.dead_zone))) for v in speeds]
    controller_target = kin.targets_from_commands(u)
    zone, span = robot.motor.dead_zone_steps, kin.span_steps
    steps = abs(speeds[wheel]) / robot.max_wheel_speed_m_s * (span - zone)
    if steps < 0.5:
        for t in (wheels_target, controller_target):
            assert kin.wheel_speeds_from_targets(t)[wheel] == 0.0
    elif not _near_half_step(zone + steps):
        assert wheels_target == controller_target, (steps, zone, span)


@given(robot_descriptions(), st.tuples(commands_u, commands_u, commands_u))
@settings(max_examples=300, deadline=None)
def test_the_one_formula_stays_in_the_servo_range_and_is_symmetric(robot, commands):
    kin, servo = Kinematics(robot), robot.servo
    targets = kin.targets_from_commands(commands)
    assert all(servo.min_target <= t <= servo.max_target for t in targets)
    assert kin.targets_from_commands([1.0] * 3) == tuple(
        servo.max_target if d > 0 else servo.min_target for d in robot.wheels.direction)
    mirrored = kin.targets_from_commands([-u for u in commands])
    for t, m, u in zip(targets, mirrored, commands):
        if not _near_half_step(min(1.0, abs(u)) * kin.span_steps):
            assert t - servo.neutral == servo.neutral - m


@given(st.floats(-1.0, 1.0, allow_nan=False), st.sampled_from([0, 6, 2.5, 40]))
@settings(max_examples=300, deadline=None)
def test_kiwi_wheels_targets_are_those_of_before_but_at_an_exact_half_step(fraction, zone):
    """The old open-loop map rounded offset = floor(zone + steps + 0.5); the one formula rounds
    neutral + u * span half to even, as the controllers always did: the same target except at an
    exact half step."""
    speed = fraction * VMAX_M_S
    steps = abs(speed) / VMAX_M_S * (127 - zone)
    old = NEUTRAL if steps < 0.5 else NEUTRAL + int(math.copysign(math.floor(zone + steps + 0.5), speed))
    if not _near_half_step(zone + steps):
        assert KIN.targets_from_wheel_speeds([speed, 0.0, 0.0], dead_zone_steps=zone)[0] == max(0, min(254, old))


def test_a_servo_with_two_spans_is_refused_by_the_kinematics_too():
    servo = dataclasses.replace(ROBOT.servo, max_target=250)
    with pytest.raises(ValueError, match="same both ways"):
        Kinematics(dataclasses.replace(ROBOT, servo=servo))


# ---- odometry --------------------------------------------------------------------------------

def test_count_delta_unwraps_16_bits():
    assert count_delta(5, 65530) == 11
    assert count_delta(65530, 5) == -11
    assert count_delta(-32767, 32767) == 2  # the firmware's signed view wraps the same way
    assert count_delta(100, 40) == 60


def _wheel_travel_m(twist_world, pose0, t_s):
    """Exact cumulative wheel travel for a constant world twist (integral of V_i over 0..t)."""
    xdot, ydot, phidot = twist_world
    phi0 = pose0[2]
    angles = np.radians(ROBOT.wheels.angles_deg)
    u0, u1 = angles + phi0, angles + phi0 + phidot * t_s
    if phidot == 0.0:
        translation = (-np.sin(u0) * xdot + np.cos(u0) * ydot) * t_s
    else:
        translation = (xdot * (np.cos(u1) - np.cos(u0)) + ydot * (np.sin(u1) - np.sin(u0))) / phidot
    return translation + L_M * phidot * t_s


def _quantisation_bounds():
    """Pose errors from counts rounded to the nearest count (|error| <= 1/2 count per wheel)."""
    half_count_m = ROBOT.meters_per_count / 2
    inverse = KIN.body_jacobian_inverse
    position_m = half_count_m * sum(np.linalg.norm(inverse[:2, j]) for j in range(3))
    heading_rad = half_count_m * np.sum(np.abs(inverse[2]))
    return position_m, heading_rad


def _drive(twist_world, pose0, duration_s, start_counts, rng):
    """Feed exact (rounded, 16-bit wrapped) counts at irregular intervals of at most 15 ms."""
    odometry = Odometry(ROBOT)
    odometry.reset(pose0)
    headings, t_s, times = [], 0.0, []
    while t_s < duration_s:
        times.append(t_s)
        t_s += rng.uniform(0.005, 0.015)
    for t_s in times:
        counts = np.rint(_wheel_travel_m(twist_world, pose0, t_s) / ROBOT.meters_per_count) + start_counts
        wrapped = [((int(c) + 0x8000) & 0xFFFF) - 0x8000 for c in counts]
        headings.append(odometry.update(wrapped, 1000.0 + t_s).heading_rad)
    return odometry, times[-1], np.array(headings)


@pytest.mark.parametrize("twist_world, pose0", [
    ((0.2, -0.1, 0.0), (0.0, 0.0, 0.0)),
    ((0.2, -0.1, 0.5), (0.5, -1.0, 0.3)),
    ((-0.15, 0.25, -0.8), (0.0, 0.0, -2.0)),
])
def test_odometry_follows_a_constant_world_twist(twist_world, pose0):
    start_counts = np.array([32700, -32700, 65500])  # every wheel crosses a 16-bit wrap
    odometry, t_s, headings = _drive(twist_world, pose0, 4.0, start_counts, np.random.default_rng(1))
    xdot, ydot, phidot = twist_world
    expected = np.array([pose0[0] + xdot * t_s, pose0[1] + ydot * t_s, pose0[2] + phidot * t_s])
    distance_m = math.hypot(xdot, ydot) * t_s
    position_error_m, heading_error_rad = _quantisation_bounds()
    # Summing the per-step rounding errors telescopes: the end errors, plus the error turned by each
    # change of the estimated heading, plus the heading error acting over the whole path.
    turned_rad = np.sum(np.abs(np.diff(headings)))
    steps_rad = np.abs(phidot) * 0.015
    bound_m = position_error_m * (2 + turned_rad) + heading_error_rad * distance_m + distance_m * steps_rad ** 2 / 24
    pose = odometry.pose
    assert abs(pose.heading_rad - expected[2]) <= heading_error_rad + 1e-12
    assert math.hypot(pose.x_m - expected[0], pose.y_m - expected[1]) <= bound_m
    assert bound_m < 0.03  # the bound is tight enough to mean something
    # Summed per update, the path length also collects the count jitter: longer, never shorter.
    assert distance_m - 2 * position_error_m <= odometry.distance_m <= 1.15 * distance_m


def test_odometry_pure_rotation_one_full_turn():
    odometry, t_s, _ = _drive((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 2 * math.pi, np.zeros(3), np.random.default_rng(2))
    position_error_m, heading_error_rad = _quantisation_bounds()
    pose = odometry.pose
    assert pose.heading_rad == pytest.approx(t_s, abs=heading_error_rad)  # not wrapped
    assert math.hypot(pose.x_m, pose.y_m) <= position_error_m * (2 + 2 * math.pi)


def test_odometry_twist_is_the_world_velocity_of_the_last_update():
    odometry = Odometry(ROBOT)
    twist_world, counts_per_m = (0.1, 0.2, 0.0), 1 / ROBOT.meters_per_count
    odometry.update([0, 0, 0], 0.0)
    for t_s in (1.0, 2.0):
        travel = KIN.wheel_speeds_from_world_twist(*twist_world, 0.0) * t_s * counts_per_m
        odometry.update(np.rint(travel).astype(int), t_s)
    position_error_m, heading_error_rad = _quantisation_bounds()
    assert odometry.twist.x_m_s == pytest.approx(0.1, abs=2 * position_error_m + 0.3 * heading_error_rad)
    assert odometry.twist.y_m_s == pytest.approx(0.2, abs=2 * position_error_m + 0.3 * heading_error_rad)
    assert odometry.twist.yaw_rad_s == pytest.approx(0.0, abs=2 * heading_error_rad)


def test_one_update_is_turned_by_the_mid_step_heading():
    odometry = Odometry(ROBOT, pose=(1.0, 2.0, 0.4), counts=(0, 0, 0))
    counts = np.array([40, -25, 60])
    body = KIN.body_jacobian_inverse @ (counts * ROBOT.meters_per_count)
    mid = 0.4 + body[2] / 2
    expected = (1.0 + math.cos(mid) * body[0] - math.sin(mid) * body[1],
                2.0 + math.sin(mid) * body[0] + math.cos(mid) * body[1], 0.4 + body[2])
    assert odometry.update(counts, 0.1) == pytest.approx(expected)


def test_reset_and_first_reading():
    odometry = Odometry(ROBOT)
    assert odometry.update([500, -7, 65535], 3.0) == Pose(0.0, 0.0, 0.0)  # sets the reference only
    odometry.update([510, 3, 9], 3.015)
    assert odometry.pose != (0.0, 0.0, 0.0) and odometry.distance_m > 0
    odometry.reset((1.0, 2.0, 3.0), counts=(10, 20, 30))
    assert odometry.pose == (1.0, 2.0, 3.0) and odometry.distance_m == 0.0
    assert odometry.update((10, 20, 30), 0.0) == (1.0, 2.0, 3.0)
    assert odometry.twist == (0.0, 0.0, 0.0)


def test_odometry_refuses_time_going_backwards_and_bad_counts():
    odometry = Odometry(ROBOT)
    odometry.update([0, 0, 0], 1.0)
    with pytest.raises(ValueError):
        odometry.update([1, 1, 1], 1.0)
    with pytest.raises(ValueError):
        odometry.update([1, 1], 2.0)


@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3))
def test_a_target_read_back_is_its_command_to_the_step(commands):
    """commands_from_targets (the cloud's record of what was sent) inverts the one formula."""
    kin = Kinematics(load_robot())
    back = kin.commands_from_targets(kin.targets_from_commands(commands))
    span = kin.span_steps
    assert all(abs(b - u) <= 0.5 / span + 1e-12 for b, u in zip(back, commands))
    assert kin.targets_from_commands(back) == kin.targets_from_commands(commands)
