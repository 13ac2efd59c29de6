"""Sonar localization against a known room: the host's range model, the filter, and the whole loop."""
import math
import random
import tomllib
from pathlib import Path

import pytest

from device_models import device  # noqa: F401  (the fixture)

from host.control.config import load_controller_config
from host.eval.runner import run_case
from host.localization.sonar_ekf import SonarLocalizer
from host.localization.wall_map import WallMap
from host.robot import load_robot
from sim_device.sonar_model import SonarArray
from host.world.load import load_world, scenario_path, world_from_dict

ROOT = Path(__file__).resolve().parents[1]
ROBOT_TOML = tomllib.loads((ROOT / "config" / "robot.toml").read_text())


@pytest.fixture(scope="module")
def robot():
    return load_robot(None)


@pytest.fixture(scope="module")
def cfg():
    return load_controller_config(None)


@pytest.mark.parametrize("name, agreeing", [("lab", 1.0), ("room", 0.97)])
def test_the_host_expects_what_the_emulator_reads(name, agreeing, cfg):
    """Two models written apart agree within a millimetre at random poses: the lab (walls only)
    everywhere, the room with its table and pillars nearly everywhere (the emulator casts seven
    rays, so near a corner or a pillar's edge it can meet another surface than the host's rays).
    The host assumes the emulator's incidence limit; it also leaves out echoes near that limit
    (trusted_incidence_deg), which this comparison does not."""
    world = load_world(scenario_path(name))
    sonar = SonarArray.from_robot_toml(ROBOT_TOML)
    incidence = cfg["localization.max_incidence_deg"]
    assert incidence == sonar.max_incidence_deg
    wall_map = WallMap.from_world(world)
    rng = random.Random(7)
    close = total = 0
    while total < 1500:
        x, y = rng.uniform(0.3, world.bounds.x_max_m - 0.3), rng.uniform(0.3, world.bounds.y_max_m - 0.3)
        if world.clearance(x, y) < 0.25:
            continue
        heading, i = rng.uniform(-math.pi, math.pi), rng.randrange(6)
        theta = heading + math.radians(sonar.angles_deg[i])
        expected = wall_map.expected_range(x + sonar.mount_radius_m * math.cos(theta),
                                           y + sonar.mount_radius_m * math.sin(theta), theta,
                                           math.radians(sonar.cone_deg) / 2, sonar.max_range_m,
                                           math.cos(math.radians(incidence)))
        read = sonar.true_range(world, x, y, heading, i)
        if expected is None and read is None:
            continue
        total += 1
        close += expected is not None and read is not None and abs(expected - read) < 1e-3
    assert close / total >= agreeing


@pytest.mark.parametrize("reverse", [False, True])
def test_a_wall_echoes_along_its_normal_whichever_way_it_is_drawn(reverse):
    """A wall 1 m ahead, square to the sensor: the echo is the perpendicular distance, from its
    normal ray, whether the segment runs left to right or right to left; turned 20 degrees (the
    normal outside the 5.5-degree half cone) it comes along the cone's edge nearest to it."""
    wall = (1.0, 2.0, 1.0, -2.0) if reverse else (1.0, -2.0, 1.0, 2.0)
    wall_map = WallMap((wall,))
    half = math.radians(5.5)
    assert wall_map.expected_range(0.0, 0.0, 0.0, half, 3.0, 0.5) == pytest.approx(1.0, abs=1e-12)
    assert wall_map.expected_range(0.0, 0.0, math.radians(20.0), half, 3.0, 0.5) == pytest.approx(
        1.0 / math.cos(math.radians(14.5)), abs=1e-12)
    # Beyond the trusted incidence the reading is left out; beyond the limit there is no echo.
    assert wall_map.expected_range(0.0, 0.0, math.radians(60.0), half, 3.0, math.cos(math.radians(60.0)),
                                   math.cos(math.radians(50.0))) is None
    assert wall_map.expected_range(0.0, 0.0, math.radians(70.0), half, 3.0, math.cos(math.radians(60.0))) is None


def test_the_frame_correction_takes_odometry_onto_the_localized_pose():
    from host.control.base import frame_correction, to_map

    rng = random.Random(5)
    for _ in range(200):
        odometry = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-4, 4))
        localized = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-4, 4))
        correction = frame_correction(odometry, localized)
        assert to_map(correction, odometry) == pytest.approx(localized, abs=1e-9)
        # A pose 1 m ahead of the odometry's, in its body frame, stays 1 m ahead of the localized one.
        ahead = (odometry[0] + math.cos(odometry[2]), odometry[1] + math.sin(odometry[2]), odometry[2])
        mapped = to_map(correction, ahead)
        assert mapped == pytest.approx((localized[0] + math.cos(localized[2]), localized[1] + math.sin(localized[2]),
                                        localized[2]), abs=1e-9)


def test_odometry_steps_are_laid_along_the_estimated_heading(robot, cfg):
    """An odometry that believes it drives along +x, from an estimate turned 0.3 rad: the estimate
    moves along its own heading, 1 m for the odometry's 1 m (no creep learnt yet)."""
    loc = SonarLocalizer(WallMap(()), robot, cfg, (0.0, 0.0, 0.3))
    loc.predict(0.0, (0.0, 0.0, 0.0))
    loc.predict(1.0, (1.0, 0.0, 0.0))
    assert loc.pose == pytest.approx((math.cos(0.3), math.sin(0.3), 0.3), abs=1e-12)


def test_a_sensor_the_robot_lacks_or_a_nan_moves_nothing(robot, cfg):
    lab = load_world(scenario_path("lab"))
    loc = SonarLocalizer(WallMap.from_world(lab), robot, cfg, (lab.start.x_m, lab.start.y_m, 0.0))
    loc.predict(0.0, loc.pose)
    before = loc.pose
    assert not loc.correct(0.0, 6, 1.0)
    assert not loc.correct(0.0, 0, float("nan"))
    assert loc.pose == before and loc.used == 0


def _drive(robot, cfg, world, creep, obstacle=None, speed_m_s=0.3, seconds=8.0, seed=3):
    """A straight drive along +x in `world`: the odometry reports each step 1 / (1 - creep) long,
    the echoes come from the emulator's sonar model (with its noise) at the true pose they
    were taken from, one sensor every 30 ms in turn. Returns the localizer and both end errors."""
    sensed = world if obstacle is None else world_from_dict(obstacle)
    sonar = SonarArray.from_robot_toml(ROBOT_TOML)
    start = (world.start.x_m, world.start.y_m, 0.0)
    loc = SonarLocalizer(WallMap.from_world(world), robot, cfg, start)
    rng = random.Random(seed)
    period = robot.link.telemetry_period_s
    c = robot.sonar.speed_of_sound_m_s
    t, next_ping, sensor = 0.0, 0.0, 0
    moving_errors = []
    while t < seconds:
        true_x = start[0] + speed_m_s * min(t, seconds - 1.0)
        odometry_x = start[0] + (true_x - start[0]) / (1.0 - creep)
        loc.predict(t, (odometry_x, start[1], 0.0))
        if 2.0 < t < seconds - 1.0:
            moving_errors.append(loc.pose[0] - true_x)
        if t >= next_ping:
            guess = sonar.read(sensed, true_x, start[1], 0.0, sensor) or 1.0
            taken = max(0.0, t - period / 2 - guess / c)
            then_x = start[0] + speed_m_s * min(taken, seconds - 1.0)
            d = sonar.read(sensed, then_x, start[1], 0.0, sensor, rng)
            if d is not None:
                loc.correct(t, sensor, d)
            sensor, next_ping = (sensor + 1) % 6, t + robot.sonar.spacing_s
        t += period
    est = loc.pose
    loc.moving_error_m = sum(moving_errors) / len(moving_errors)
    return loc, math.hypot(est[0] - true_x, est[1] - start[1]), abs(odometry_x - true_x)


def test_a_creeping_robot_is_found_by_the_walls(robot, cfg):
    lab = world_from_dict({"name": "lab-left", "description": "the lab, started near its west wall",
                           "bounds": {"x_min_m": 0.0, "x_max_m": 5.0, "y_min_m": 0.0, "y_max_m": 3.0,
                                      "walls_at_bounds": True}, "start": {"x_m": 1.0, "y_m": 1.5}})
    loc, error_m, odometry_error_m = _drive(robot, cfg, lab, creep=0.03)
    assert odometry_error_m > 0.06  # 2.1 m driven, 3 % creep
    assert error_m < 0.01
    assert loc.creep == pytest.approx(0.03, abs=0.01)
    assert loc.used > 100


def test_late_echoes_are_placed_where_they_were_taken(robot, cfg):
    """At 0.5 m/s an echo reported half a period and a flight after it was taken is 5-8 mm old:
    placed at the pose of the frame, the estimate would trail the robot by about that much (6.7
    mm over these eight drives); placed where it was taken, the trail is within the noise."""
    lab = world_from_dict({"name": "lab-left", "description": "the lab, started near its west wall",
                           "bounds": {"x_min_m": 0.0, "x_max_m": 5.0, "y_min_m": 0.0, "y_max_m": 3.0,
                                      "walls_at_bounds": True}, "start": {"x_m": 1.0, "y_m": 1.5}})
    trails = [_drive(robot, cfg, lab, creep=0.03, speed_m_s=0.5, seconds=6.0, seed=seed)[0].moving_error_m
              for seed in range(1, 9)]
    assert abs(sum(trails) / len(trails)) < 0.0035


def test_echoes_off_an_unmapped_obstacle_are_left_out(robot, cfg):
    """A pillar the map does not hold stands in the 0-degree sensor's view the whole drive."""
    base = {"name": "lab-pillar", "description": "the lab with a pillar ahead",
            "bounds": {"x_min_m": 0.0, "x_max_m": 5.0, "y_min_m": 0.0, "y_max_m": 3.0, "walls_at_bounds": True},
            "start": {"x_m": 1.0, "y_m": 1.5}}
    mapped = world_from_dict(base)
    with_pillar = {**base, "circle": [{"x_m": 4.4, "y_m": 1.5, "radius_m": 0.15}]}
    loc, error_m, _ = _drive(robot, cfg, mapped, creep=0.03, obstacle=with_pillar)
    assert loc.rejected > 20
    assert error_m < 0.015


def test_no_walls_in_range_leaves_odometry_as_it_is(robot, cfg):
    hall = world_from_dict({"name": "hall", "description": "walls beyond the sonars' reach",
                            "bounds": {"x_min_m": -5.0, "x_max_m": 12.0, "y_min_m": -5.0, "y_max_m": 8.0,
                                       "walls_at_bounds": True}, "start": {"x_m": 2.0, "y_m": 1.5}})
    loc, error_m, odometry_error_m = _drive(robot, cfg, hall, creep=0.03)
    assert loc.used == loc.rejected == 0
    assert error_m == pytest.approx(odometry_error_m, abs=1e-9)


def test_in_the_lab_fapc_tracks_through_the_slip(robot, cfg):
    """The ellipse under the combined disturbances (3 % slip among them), in the walled lab: with
    the walls FAPC's error is under half of what odometry alone leaves it. Its predicted pose
    comes from the wheels, so this holds only if the loop carries it into the map's frame."""
    localized, record, _ = run_case("fapc", "ellipse", "combined-40%", robot, cfg, seed=2, world="lab")
    alone, _, _ = run_case("fapc", "ellipse", "combined-40%", robot, cfg, seed=2, world="lab", localize=False)
    assert localized["collisions"] == alone["collisions"] == 0
    assert localized["rms_xtrack_cm"] < 1.0 < 2.0 < alone["rms_xtrack_cm"]
    assert record.localizer.creep == pytest.approx(0.03, abs=0.015)


@pytest.mark.parametrize("controller", ["pid", "open"])
def test_the_estimate_ends_where_the_robot_stands(controller, robot, cfg):
    """Whatever the controller, at rest at the end the localized pose is within 1.5 cm of the
    truth, where the odometry is off by the slip: 6 cm after the line, 2.4 cm after the 0.8 m that
    open loop drives with motors 40 % weak."""
    _, record, _ = run_case(controller, "line", "combined-40%", robot, cfg, seed=2, world="lab")
    last = record.rows[-1]
    odometry = math.hypot(last["odometry_x_m"] - last["true_x_m"], last["odometry_y_m"] - last["true_y_m"])
    localized = math.hypot(last["x_m"] - last["true_x_m"], last["y_m"] - last["true_y_m"])
    assert localized < 0.015 < 0.02 < odometry


def test_the_real_firmware_feeds_the_localizer_as_the_model_does(device, robot, cfg):
    """The line under the 3 % slip and a weak motor, in the lab, against the Python device model
    and against the AVR image under simavr: the sonar schedule, the echo's cm and its counter as
    the firmware makes them bring the robot to the true end, where odometry alone misses it."""
    from host.eval.cases import SCENARIOS
    from host.eval.metrics import summarize
    from host.run import RunSpec, run

    ends = {}
    for room in (load_world(scenario_path("lab")), None):
        outcome = run(RunSpec(robot, cfg, device.url("lab", seed=1, slip_fraction=0.03, gain=0.6),
                              reference=SCENARIOS["line"](), timeout_s=2.0, room=room, avoid=False))
        record = outcome.record
        ends[room is not None] = summarize(record, outcome.reference.duration_s)["final_error_cm"]
        if room is not None:
            assert record.localizer.used > 150
            assert record.localizer.creep == pytest.approx(0.03, abs=0.01)
    assert ends[True] < 1.5 and ends[False] > 4.0


def test_the_demo_room_knows_its_walls_not_its_obstacles():
    world = load_world(scenario_path("two_obstacles_lab"))
    walls = WallMap.from_world(world, walls_only=True)
    assert len(walls.segments) == 4 and walls.circles == ()
    assert len(WallMap.from_world(world).circles) == 2
