"""Emulator physics: servo mapping, motors, traction and slip, encoders, stability and cost."""
import math
import random
import time
import tomllib

import numpy as np
import pytest

from sim_device.physics import MotorParams, Plant, PlantParams
from host.world.load import load_world, scenario_path

ROOT = scenario_path("empty").parent.parent
ROBOT = tomllib.loads((ROOT / "config" / "robot.toml").read_text())
PARAMS = PlantParams.from_robot_toml(ROBOT)
MOTOR = MotorParams.from_robot_toml(ROBOT)
R_M, L_M = PARAMS.wheel_radius_m, PARAMS.center_distance_m
# The model's Jacobian: contact speed along wheel i's drive direction from the body twist.
J = np.array([[-math.sin(math.radians(a)), math.cos(math.radians(a)), L_M] for a in PARAMS.wheel_angles_deg])
J_INV = np.linalg.inv(J)
COUNT_M = 2 * math.pi * R_M / PARAMS.counts_per_rev


def _targets(twist, motor=MOTOR):
    speeds = J @ np.asarray(twist) / R_M
    return [motor.target_for(float(w), i) for i, w in enumerate(speeds)]


def _kinematic_twist(plant):
    return J_INV @ (R_M * np.asarray(plant.commanded_speeds_rad_s))


def _run(plant, dt_s, seconds, targets):
    for _ in range(int(round(seconds / dt_s))):
        plant.step(dt_s, targets)


def _ramp(plant, dt_s, start, end, seconds, steps=20):
    for k in range(1, steps + 1):
        twist = [a + (b - a) * k / steps for a, b in zip(start, end)]
        _run(plant, dt_s, seconds / steps, _targets(twist))


def test_params_come_from_robot_toml():
    assert (PARAMS.mass_kg, PARAMS.inertia_kg_m2, PARAMS.wheel_radius_m) == (12.0, 0.184, 0.0762)
    assert PARAMS.wheel_angles_deg == (30.0, 270.0, 150.0) and PARAMS.counts_per_rev == 144
    assert (MOTOR.no_load_rpm, MOTOR.time_constant_s, MOTOR.dead_zone_steps) == (95.0, 0.08, 6)
    assert MotorParams.from_robot_toml(ROBOT, gain=0.6).gain == 0.6
    assert PlantParams.from_robot_toml(ROBOT, mu=0.3).mu == 0.3


def test_servo_target_to_wheel_speed():
    top = 95.0 / 60.0 * 2.0 * math.pi
    assert MOTOR.command_rad_s(254, 0) == pytest.approx(top)
    assert MOTOR.command_rad_s(0, 0) == pytest.approx(-top)
    assert [MOTOR.command_rad_s(127 + d, 1) for d in range(-6, 7)] == [0.0] * 13
    assert MOTOR.command_rad_s(134, 2) == pytest.approx(top / 121)
    assert MOTOR.command_rad_s(190, 0) == pytest.approx(top * 57 / 121)
    assert top * R_M == pytest.approx(0.758, abs=1e-3)  # the kit's no-load surface speed
    reversed_wheel = MotorParams(direction=(1, -1, 1))
    assert reversed_wheel.command_rad_s(254, 1) == pytest.approx(-top)
    assert MotorParams(gain=1.4).command_rad_s(254, 0) == pytest.approx(1.4 * top)
    with pytest.raises(ValueError):
        MOTOR.command_rad_s(255, 0)


def test_pure_x_motion_reaches_the_kinematic_speed():
    plant = Plant(PARAMS, MOTOR)
    _ramp(plant, 0.001, (0, 0, 0), (0.3, 0, 0), 1.0)
    saturated = False
    for _ in range(1000):  # a dozen motor time constants
        plant.step(0.001, _targets((0.3, 0, 0)))
        saturated |= any(plant.saturated)
    assert not saturated
    expected = _kinematic_twist(plant)
    assert expected[0] == pytest.approx(0.3, rel=0.02) and abs(expected[1]) < 1e-3 and abs(expected[2]) < 0.01
    assert np.allclose(plant.twist_body, expected, rtol=0, atol=0.003 * 0.3)
    assert plant.wheel_speeds_rad_s == pytest.approx(plant.commanded_speeds_rad_s, rel=1e-4)


@pytest.mark.parametrize("dt_s", [0.001, 0.005])
def test_encoder_odometry_matches_ground_truth_over_5_m(dt_s):
    plant = Plant(PARAMS, MOTOR)
    angles, odometry = np.zeros(3), np.zeros(3)

    def drive(seconds, twist):
        nonlocal angles
        for _ in range(int(round(seconds / dt_s))):
            plant.step(dt_s, _targets(twist))
            now = np.asarray(plant.wheel_angles_rad)
            body = J_INV @ ((now - angles) * R_M)
            angles = now
            mid = odometry[2] + body[2] / 2
            odometry[:] += (math.cos(mid) * body[0] - math.sin(mid) * body[1],
                            math.sin(mid) * body[0] + math.cos(mid) * body[1], body[2])

    for k in range(1, 21):
        drive(0.05, (0.4 * k / 20, 0, 0))
    drive(11.0, (0.4, 0, 0))
    for k in range(19, -1, -1):
        drive(0.05, (0.4 * k / 20, 0, 0))
    drive(1.0, (0, 0, 0))
    x, y, phi = plant.pose
    assert 4.7 < x < 4.9 and abs(y) < 0.01 and abs(phi) < 0.005
    # Exact wheel angles: only the rollers' rolling-resistance creep separates the two.
    assert np.allclose(odometry, plant.pose, rtol=0, atol=0.001 * x)
    # Encoder counts (floor of the angle) through the inverse Jacobian: within a few counts.
    from_counts = J_INV @ (np.asarray(plant.counts) * COUNT_M)
    assert np.allclose(from_counts[:2], (x, y), rtol=0, atol=3 * COUNT_M)
    assert abs(from_counts[2] - phi) < 3 * COUNT_M / L_M


def test_encoder_counts_are_the_floor_of_the_angle():
    plant = Plant(PARAMS, MOTOR)
    _run(plant, 0.002, 1.7, [254, 0, 150])
    for angle, count in zip(plant.wheel_angles_rad, plant.counts):
        assert count == math.floor(angle / (2 * math.pi) * 144)
    assert plant.counts[1] < 0


def test_pure_rotation():
    plant = Plant(PARAMS, MOTOR)
    _run(plant, 0.001, 1.0, [150, 150, 150])
    x, y, _ = plant.pose
    wz = R_M * MOTOR.command_rad_s(150, 0) / L_M
    assert plant.twist_body[2] == pytest.approx(wz, rel=1e-3)
    assert math.hypot(x, y) < 1e-6


def test_neutral_targets_stay_still_even_with_motor_noise():
    plant = Plant(PARAMS, MotorParams.from_robot_toml(ROBOT, noise_std=0.05), 1.0, 2.0, 0.5)
    _run(plant, 0.005, 10.0, [127, 127, 127])
    assert plant.pose == (1.0, 2.0, 0.5) and plant.counts == (0, 0, 0)


def test_dead_zone_gives_no_motion():
    plant = Plant(PARAMS, MOTOR)
    _run(plant, 0.005, 5.0, [133, 121, 130])
    assert plant.pose == (0.0, 0.0, 0.0) and plant.distance_m == 0.0
    _run(plant, 0.005, 1.0, [134, 127, 127])
    assert plant.distance_m > 0.0


def test_full_targets_reach_full_speed():
    plant = Plant(PARAMS, MOTOR)
    _run(plant, 0.005, 1.0, [254, 254, 254])
    top = MOTOR.max_speed_rad_s
    assert plant.wheel_speeds_rad_s == pytest.approx((top, top, top), rel=1e-4)
    assert plant.twist_body[2] == pytest.approx(R_M * top / L_M, rel=1e-3)


def test_a_large_step_slips_and_a_gentle_ramp_does_not():
    plant = Plant(PARAMS, MOTOR)
    slipped = False
    for _ in range(300):
        plant.step(0.001, _targets((0.7, 0, 0)))
        slipped |= any(plant.saturated)
    assert slipped
    gentle = Plant(PARAMS, MOTOR)
    for k in range(1, 101):
        _run(gentle, 0.001, 0.02, _targets((0.7 * k / 100, 0, 0)))
        assert not any(gentle.saturated) and max(map(abs, gentle.slip_m_s)) < 0.005


def test_a_low_mu_wheel_slips():
    slippery, reference = Plant(PARAMS, MOTOR), Plant(PARAMS, MOTOR)
    for plant in (slippery, reference):
        _ramp(plant, 0.001, (0, 0, 0), (0.3, 0, 0), 1.0)
    slippery.add_slip_event(1, slippery.time_s, 0.5, 0.05)
    peak_slip = 0.0
    for plant in (slippery, reference):
        for _ in range(500):  # speeding up and turning while wheel 1 is on a slippery patch
            plant.step(0.001, _targets((0.5, 0.0, 0.5)))
            if plant is slippery:
                peak_slip = max(peak_slip, abs(plant.slip_m_s[1]))
                assert plant.saturated[1]
                assert abs(plant.traction_n[1]) <= 0.05 * PARAMS.mu * PARAMS.normal_load_n + 1e-9
    assert peak_slip > 0.05
    assert math.dist(slippery.pose[:2], reference.pose[:2]) > 0.01
    _run(slippery, 0.001, 1.0, _targets((0.5, 0.0, 0.5)))
    assert not any(slippery.saturated)


def test_slip_fraction_makes_the_encoders_over_read():
    plant = Plant(PARAMS, MOTOR)
    plant.slip_fraction = 0.1
    _ramp(plant, 0.001, (0, 0, 0), (0.3, 0, 0), 1.0)
    _run(plant, 0.001, 1.0, _targets((0.3, 0, 0)))
    assert plant.twist_body[0] == pytest.approx(0.9 * _kinematic_twist(plant)[0], rel=0.01)


def test_stable_at_5_ms_under_random_targets():
    rng = random.Random(11)
    plant = Plant(PARAMS, MotorParams.from_robot_toml(ROBOT, noise_std=0.03), seed=5)
    # Kinetic energy is largest at a corner of the wheel-speed cube (all wheels at full speed).
    top = R_M * MOTOR.max_speed_rad_s
    twists = [J_INV @ (top * (2 * np.array(signs) - 1)) for signs in np.ndindex(2, 2, 2)]
    bound = max(0.5 * PARAMS.mass_kg * (t[0] ** 2 + t[1] ** 2) + 0.5 * PARAMS.inertia_kg_m2 * t[2] ** 2
                for t in twists)
    peak = 0.0
    for _ in range(600):  # 60 s
        targets = [rng.randint(0, 254) for _ in range(3)]
        for _ in range(20):
            plant.step(0.005, targets)
            peak = max(peak, plant.kinetic_energy_j)
    assert all(math.isfinite(v) for v in plant.pose + plant.twist_world)
    assert peak < 1.2 * bound


def test_a_coasting_body_only_loses_energy():
    plant = Plant(PARAMS, MOTOR)
    _ramp(plant, 0.005, (0, 0, 0), (0.3, 0.2, 0.5), 1.0)
    for wheel in range(3):
        plant.add_slip_event(wheel, plant.time_s, 10.0, 0.0)
    energy = plant.kinetic_energy_j
    assert energy > 0.5
    for _ in range(400):
        plant.step(0.005, [127, 127, 127])
        assert plant.kinetic_energy_j <= energy + 1e-12
        energy = plant.kinetic_energy_j


def test_the_step_size_does_not_change_the_answer():
    fine, coarse = Plant(PARAMS, MOTOR), Plant(PARAMS, MOTOR)
    for twist in ((0.2, 0.1, 0.3), (0.2, 0.1, 0.3), (-0.1, 0.3, -0.5), (0, 0, 0)):
        _run(fine, 0.001, 1.0, _targets(twist))
        _run(coarse, 0.005, 1.0, _targets(twist))
    assert np.allclose(fine.pose, coarse.pose, atol=2e-3)


def test_irregular_steps_agree_with_fine_steps_through_slip():
    """Event-driven callers step irregularly; a step from rest slides a wheel (Coulomb switches)."""
    rng = random.Random(1)
    fine, irregular = Plant(PARAMS, MOTOR), Plant(PARAMS, MOTOR)
    limit = PARAMS.mu * PARAMS.normal_load_n
    for targets, seconds in (((97, 181, 97), 3.0), ((127, 127, 127), 1.0)):
        _run(fine, 0.0005, seconds, targets)
        elapsed = 0.0
        while elapsed < seconds - 1e-9:
            dt_s = min(rng.uniform(0.0005, 0.015), seconds - elapsed)
            irregular.step(dt_s, targets)
            elapsed += dt_s
            for slip, force, sliding in zip(irregular.slip_m_s, irregular.traction_n, irregular.saturated):
                if sliding:  # a sliding wheel pushes the way it slips, at its limit
                    assert slip * force > 0 and abs(force) == pytest.approx(limit)
                else:
                    assert abs(force) <= limit + 1e-9
    assert np.allclose(irregular.pose[:2], fine.pose[:2], atol=3e-3)
    assert abs(irregular.pose[2] - fine.pose[2]) < 2e-4


def test_deterministic_with_a_seed():
    def final(seed):
        plant = Plant(PARAMS, MotorParams.from_robot_toml(ROBOT, noise_std=0.05), seed=seed)
        _run(plant, 0.005, 3.0, [200, 60, 140])
        return plant.pose, plant.counts
    assert final(3) == final(3)
    assert final(3) != final(4)


def test_collision_with_a_scenario_obstacle():
    world = load_world(scenario_path("two_obstacles"))
    plant = Plant(PARAMS, MOTOR, world.start.x_m, world.start.y_m, world.start.heading_rad)
    assert not plant.collides(world, 0.234)
    plant.reset(1.2, 0.0, 0.0)
    assert plant.collides(world, 0.234) and not plant.collides(world, 0.1)


def test_step_cost():
    plant = Plant(PARAMS, MotorParams.from_robot_toml(ROBOT, noise_std=0.02))
    targets = _targets((0.3, 0.1, 0.2))
    for dt_s in (0.001, 0.005):
        best = math.inf
        for _ in range(3):
            start = time.perf_counter()
            for _ in range(2000):
                plant.step(dt_s, targets)
            best = min(best, (time.perf_counter() - start) / 2000)
        assert best < 50e-6, f"{best * 1e6:.1f} us per step at dt = {dt_s * 1e3:.0f} ms"
