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
from sim_device.world import load_world, scenario_path, world_from_dict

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
    rays, so near a corner or a pillar's edge it can meet another surface than the host's rays)."""
    world = load_world(scenario_path(name))
    incidence = cfg["localization.max_incidence_deg"]
    sonar = SonarArray.from_robot_toml(ROBOT_TOML, max_incidence_deg=incidence)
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
    while t < seconds:
        true_x = start[0] + speed_m_s * min(t, seconds - 1.0)
        odometry_x = start[0] + (true_x - start[0]) / (1.0 - creep)
        loc.predict(t, (odometry_x, start[1], 0.0))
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
    return loc, math.hypot(est[0] - true_x, est[1] - start[1]), abs(odometry_x - true_x)


def test_a_creeping_robot_is_found_by_the_walls(robot, cfg):
    lab = load_world(scenario_path("lab"))
    lab = world_from_dict({"name": "lab-left", "description": "the lab, started near its west wall",
                           "bounds": {"x_min_m": 0.0, "x_max_m": 5.0, "y_min_m": 0.0, "y_max_m": 3.0,
                                      "walls_at_bounds": True}, "start": {"x_m": 1.0, "y_m": 1.5}})
    loc, error_m, odometry_error_m = _drive(robot, cfg, lab, creep=0.03)
    assert odometry_error_m > 0.06  # 2.1 m driven, 3 % creep
    assert error_m < 0.01
    assert loc.creep == pytest.approx(0.03, abs=0.01)
    assert loc.used > 100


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
    from host.control.session import ControlSession
    from host.eval.cases import SCENARIOS, make_controller
    from host.eval.metrics import summarize
    from host.eval.runner import world_map
    from host.link import Link

    ends = {}
    for wall_map in (world_map("lab"), None):
        link = Link.open(device.url("lab", seed=1, slip_fraction=0.03, gain=0.6))
        try:
            link.connect(timeout_s=2.0)
            emu = link.port.emulator
            reference = SCENARIOS["line"]()
            session = ControlSession(link, robot, make_controller("fapc", robot, cfg), reference, cfg,
                                     origin=emu.plant.pose, emulator=emu, wall_map=wall_map)
            record = session.run()
        finally:
            link.close()
        ends[wall_map is not None] = summarize(record, reference.duration_s)["final_error_cm"]
        if wall_map is not None:
            assert record.localizer.used > 150
            assert record.localizer.creep == pytest.approx(0.03, abs=0.01)
    assert ends[True] < 1.5 and ends[False] > 4.0
