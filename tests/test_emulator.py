"""The emulated robot as the host sees it: open-loop drives land where the truth says, odometry, stops."""
import math

import pytest

import sim_device
from host.kinematics import Kinematics, Odometry
from host.link import Link
from host.robot import load_robot
from sim_device.emulator import Emulator, EmulatorConfig
from host.world.load import WorldError

sim_device.register()
ROBOT = load_robot()
KIN = Kinematics(ROBOT)


def drive(url, twist, seconds):
    link = Link.open(url)
    link.connect()
    emulator = link.port.emulator
    first = link.next_sample(0.1)
    odometry = Odometry(ROBOT, pose=emulator.plant.pose, counts=first.counts)
    targets = KIN.targets_from_wheel_speeds(KIN.wheel_speeds_from_body_twist(*twist))
    t_end = first.t_mcu_s + seconds
    sample = first
    while sample.t_mcu_s < t_end:
        link.send_targets(targets)
        sample = link.next_sample(0.1)
        odometry.update(sample.counts, sample.t_mcu_s)
    link.stop()
    return link, emulator, odometry


def test_open_loop_straight_line_lands_where_the_kinematics_say():
    link, emu, odometry = drive("emu://empty?seed=1&latency_ms=10&jitter_ms=3", (0.3, 0.0, 0.0), 3.0)
    x, y, phi = emu.plant.pose
    start = emu.world.start
    # Expected shortfall: the first command arrives ~20 ms late and the motors lag by their
    # 80 ms time constant: (0.02 + 0.08) s x 0.3 m/s = 3 cm; allow 5 cm in all.
    assert abs((x - start.x_m) - 0.9) < 0.05
    assert abs(y - start.y_m) < 0.02 and abs(phi) < math.radians(2)


def _quantisation_bound_m(distance_m):
    """What count quantisation alone allows: each wheel's count lags its angle by up to one
    count, so the heading is off by up to 3 counts / (3 L) = mpc / L, and the position drifts by
    that angle times the distance, plus up to ~3 counts of travel."""
    mpc = ROBOT.meters_per_count
    return mpc / ROBOT.wheels.center_distance_m * distance_m + 3 * mpc


def test_odometry_agrees_with_ground_truth_without_slip_translating():
    link, emu, odometry = drive("emu://empty?seed=2&mu=2.0", (0.25, 0.15, 0.0), 8.0)
    x, y, phi = emu.plant.pose
    assert emu.plant.distance_m > 2.0
    assert max(abs(s) for s in emu.plant.slip_m_s) < 1e-3
    assert math.dist((x, y), odometry.pose[:2]) < _quantisation_bound_m(emu.plant.distance_m)
    assert abs(phi - odometry.pose.heading_rad) <= ROBOT.meters_per_count / ROBOT.wheels.center_distance_m


def test_odometry_agrees_with_ground_truth_without_slip_turning():
    link, emu, odometry = drive("emu://empty?seed=2&mu=2.0", (0.2, 0.15, 0.3), 6.0)
    x, y, phi = emu.plant.pose
    # Turning and accelerating, the traction's compliance adds a little (below 25 %) to the
    # quantisation: the contact still creeps under load where mu is high.
    assert math.dist((x, y), odometry.pose[:2]) < 1.25 * _quantisation_bound_m(emu.plant.distance_m)
    assert abs(phi - odometry.pose.heading_rad) <= 1.25 * ROBOT.meters_per_count / ROBOT.wheels.center_distance_m


def test_the_firmware_model_stops_the_motors_when_the_host_falls_silent():
    emulator = Emulator(EmulatorConfig(world="empty", seed=1))
    from host.protocol import messages as msg

    emulator.host_write(msg.encode_set(1, (200, 200, 200)))
    emulator.advance_to(0.2)
    assert emulator.firmware.targets == (200, 200, 200)
    sent_at = 0.0
    arrival = emulator.firmware._last_motion
    assert arrival > sent_at
    emulator.advance_to(arrival + 0.2499)
    assert emulator.firmware.targets == (200, 200, 200)
    emulator.advance_to(arrival + 0.2501)
    assert emulator.firmware.targets == (127, 127, 127)
    emulator.advance_to(arrival + 1.5)
    assert max(abs(w) for w in emulator.plant.wheel_speeds_rad_s) < 1e-3


def test_sonars_see_the_first_obstacle_of_the_paper_scenario():
    link = Link.open("emu://two_obstacles?seed=3")
    link.connect()
    readings = {}
    while link.clock() < 1.0:
        s = link.next_sample(0.1)
        if s.new_sonar:
            readings[s.sonar_sensor] = s.sonar_m
    # Obstacle at x = 1.5 m, radius 0.15 m; sensor 1 sits 0.175 m ahead of the centre at x = 0.
    assert readings[0] == pytest.approx(1.5 - 0.15 - 0.175, abs=0.03)
    assert readings[3] is None  # nothing behind within 3 m


def test_an_invalid_world_is_refused_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ndescription = "y"\n[start]\nx_m = 0\ny_m = 0\nheading_deg = 0\n'
                   '[[circle]]\nx_m = 1\ny_m = 1\nradius_m = -2\n')
    with pytest.raises(WorldError) as info:
        Emulator(EmulatorConfig(world=bad))
    assert "\n" not in str(info.value) and "radius_m" in str(info.value)
