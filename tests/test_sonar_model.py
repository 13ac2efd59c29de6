"""Sonar ray-casting: geometry of the reading, the 11-degree cone, incidence, range, noise, cost."""
import math
import random
import statistics
import time
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_device.sonar_model import NO_ECHO_WIDTH_US, SonarArray, echo_width_us
from host.world.load import load_world, scenario_path, world_from_dict

ROOT = scenario_path("empty").parent.parent
MOUNT_M = 0.175
SONAR = SonarArray(angles_deg=(0, 60, 120, 180, 240, 300), mount_radius_m=MOUNT_M)


def _world(**extra):
    data = {"name": "t", "description": "test", "start": {"x_m": 0.0, "y_m": 0.0}}
    data.update(extra)
    return world_from_dict(data, "t.toml")


def _wall(x1, y1, x2, y2):
    return {"x1_m": x1, "y1_m": y1, "x2_m": x2, "y2_m": y2}


def _circle(x, y, r):
    return {"x_m": x, "y_m": y, "radius_m": r}


def _polar(distance, deg):
    return (distance * math.cos(math.radians(deg)), distance * math.sin(math.radians(deg)))


def test_wall_straight_ahead_reads_from_the_sensor_not_the_centre():
    world = _world(wall=[_wall(1.0, -2.0, 1.0, 2.0), _wall(-1.0, -2.0, -1.0, 2.0)])
    assert SONAR.read(world, 0.0, 0.0, 0.0, 0) == pytest.approx(1.0 - MOUNT_M, abs=1e-12)
    assert SONAR.read(world, 0.0, 0.0, 0.0, 3) == pytest.approx(1.0 - MOUNT_M, abs=1e-12)
    # Turned half a turn, sensor 0 sees the wall behind; at 60 degrees sensor 5 (300) looks along +x.
    assert SONAR.read(world, 0.0, 0.0, math.pi, 0) == pytest.approx(1.0 - MOUNT_M, abs=1e-12)
    assert SONAR.read(world, 0.2, 0.0, math.pi / 3, 5) == pytest.approx(0.8 - MOUNT_M, abs=1e-12)


def test_circle_at_a_known_distance_reads_its_nearest_point():
    world = _world(circle=[_circle(2.0, 0.0, 0.2)])
    assert SONAR.read(world, 0.0, 0.0, 0.0, 0) == pytest.approx(2.0 - 0.2 - MOUNT_M, abs=1e-12)
    # Off the axis but inside the cone: the echo comes back along the circle's normal.
    sx, sy = MOUNT_M, 0.0
    cx, cy = sx + 1.0 * math.cos(math.radians(4.0)), sy + 1.0 * math.sin(math.radians(4.0))
    world = _world(circle=[_circle(cx, cy, 0.1)])
    assert SONAR.read(world, 0.0, 0.0, 0.0, 0) == pytest.approx(0.9, abs=1e-9)


def test_range_limits():
    assert SONAR.read(_world(), 0.0, 0.0, 0.0, 0) is None
    far = _world(wall=[_wall(MOUNT_M + 3.05, -2.0, MOUNT_M + 3.05, 2.0)])
    assert SONAR.read(far, 0.0, 0.0, 0.0, 0) is None
    near_max = _world(wall=[_wall(MOUNT_M + 2.95, -2.0, MOUNT_M + 2.95, 2.0)])
    assert SONAR.read(near_max, 0.0, 0.0, 0.0, 0) == pytest.approx(2.95)
    too_close = _world(wall=[_wall(MOUNT_M + 0.01, -2.0, MOUNT_M + 0.01, 2.0)])
    assert SONAR.read(too_close, 0.0, 0.0, 0.0, 0) == 0.02


def test_the_cone_is_11_degrees_wide():
    sx = MOUNT_M
    def seen(deg, radius=0.05):
        x, y = _polar(1.0, deg)
        return SONAR.read(_world(circle=[_circle(sx + x, y, radius)]), 0.0, 0.0, 0.0, 0)
    assert seen(8.0) is None                              # spans 5.1..10.9 deg: outside
    assert seen(-8.0) is None
    assert seen(5.5) == pytest.approx(0.95, abs=1e-9)     # centre on the cone's edge
    assert seen(-5.5) == pytest.approx(0.95, abs=1e-9)
    edge = seen(6.0)                                      # only the edge ray touches it
    assert edge is not None and 0.95 < edge < 0.96


def test_a_grazing_wall_sends_no_echo_back():
    def wall_at_incidence(deg):
        # A wall through the point 1 m ahead of the sensor whose normal is deg off the axis.
        px, py = MOUNT_M + 1.0, 0.0
        tx, ty = -math.sin(math.radians(deg)), math.cos(math.radians(deg))
        return _wall(px - 3 * tx, py - 3 * ty, px + 3 * tx, py + 3 * ty)
    assert SONAR.read(_world(wall=[wall_at_incidence(70.0)]), 0.0, 0.0, 0.0, 0) is None
    seen = SONAR.read(_world(wall=[wall_at_incidence(45.0)]), 0.0, 0.0, 0.0, 0)
    assert seen is not None and seen < 1.0  # the nearer edge of the cone hears it first
    # The grazing wall also hides a pillar behind it: the pulse is reflected away.
    hidden = _world(wall=[wall_at_incidence(70.0)], circle=[_circle(MOUNT_M + 2.0, 0.0, 0.2)])
    assert SONAR.read(hidden, 0.0, 0.0, 0.0, 0) is None
    limit = SonarArray(angles_deg=(0,), mount_radius_m=MOUNT_M, max_incidence_deg=80.0)
    assert limit.read(_world(wall=[wall_at_incidence(70.0)]), 0.0, 0.0, 0.0, 0) is not None


def test_the_nearest_obstacle_wins_and_shadows_what_is_behind():
    world = _world(circle=[_circle(2.0, 0.0, 0.2), _circle(1.0, 0.0, 0.1)])
    assert SONAR.read(world, 0.0, 0.0, 0.0, 0) == pytest.approx(1.0 - 0.1 - MOUNT_M)
    world = _world(polygon=[{"points": [[1.0, -0.5], [1.5, -0.5], [1.5, 0.5], [1.0, 0.5]]}],
                   circle=[_circle(3.0, 0.0, 0.2)])
    assert SONAR.read(world, 0.0, 0.0, 0.0, 0) == pytest.approx(1.0 - MOUNT_M)


def test_noise_statistics_are_as_configured_and_reproducible():
    world = _world(wall=[_wall(MOUNT_M + 1.5, -2.0, MOUNT_M + 1.5, 2.0)])
    rng = random.Random(7)
    readings = [SONAR.read(world, 0.0, 0.0, 0.0, 0, rng) for _ in range(4000)]
    sigma = 0.005 + 0.005 * 1.5
    assert statistics.fmean(readings) == pytest.approx(1.5, abs=4 * sigma / math.sqrt(4000))
    assert statistics.stdev(readings) == pytest.approx(sigma, rel=0.05)
    again = random.Random(7)
    assert [SONAR.read(world, 0.0, 0.0, 0.0, 0, again) for _ in range(4000)] == readings
    gen = np.random.default_rng(7)
    from_numpy = [SONAR.read(world, 0.0, 0.0, 0.0, 0, gen) for _ in range(2000)]
    assert statistics.stdev(from_numpy) == pytest.approx(sigma, rel=0.08)
    gen2 = np.random.default_rng(7)
    assert [SONAR.read(world, 0.0, 0.0, 0.0, 0, gen2) for _ in range(2000)] == from_numpy


def test_dropouts_happen_at_the_configured_rate():
    world = _world(wall=[_wall(1.0, -2.0, 1.0, 2.0)])
    lossy = SonarArray(angles_deg=(0,), mount_radius_m=MOUNT_M, dropout_probability=0.3)
    rng = random.Random(3)
    readings = [lossy.read(world, 0.0, 0.0, 0.0, 0, rng) for _ in range(5000)]
    assert sum(r is None for r in readings) / 5000 == pytest.approx(0.3, abs=0.03)


def test_echo_pulse_width():
    assert echo_width_us(1.0, 20.0) == pytest.approx(5822.4, abs=0.1)
    assert echo_width_us(1.0, 0.0) == pytest.approx(2e6 / 331.5)
    assert SONAR.echo_width_us(None) == NO_ECHO_WIDTH_US == 18500.0
    assert SONAR.echo_width_us(0.5) == pytest.approx(echo_width_us(0.5, 20.0))


def test_built_from_robot_toml():
    robot = tomllib.loads((ROOT / "config" / "robot.toml").read_text())
    sonar = SonarArray.from_robot_toml(robot, rays=9)
    assert sonar.angles_deg == (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)
    assert (sonar.mount_radius_m, sonar.cone_deg, sonar.rays) == (0.175, 11.0, 9)
    with pytest.raises(ValueError, match="odd"):
        SonarArray(angles_deg=(0,), mount_radius_m=0.1, rays=6)


def test_reading_cost_is_small():
    room = load_world(scenario_path("room"))
    clutter = _world(circle=[_circle(1.0 + 0.4 * i, 0.6 * ((i % 3) - 1), 0.1) for i in range(12)],
                     polygon=[{"points": [[x, 1.5], [x + 0.3, 1.5], [x + 0.3, 1.8], [x, 1.8]]}
                              for x in (0.5, 1.5, 2.5)],
                     wall=[_wall(-1.0 + 0.6 * i, -2.0, -0.7 + 0.6 * i, -2.2) for i in range(10)])  # 25 obstacles
    rng = random.Random(1)
    for world in (room, clutter):
        best = math.inf
        for _ in range(3):
            start = time.perf_counter()
            for k in range(600):
                SONAR.read(world, 0.8, 0.2, 0.001 * k, k % 6, rng)
            best = min(best, (time.perf_counter() - start) / 600)
        assert best < 100e-6, f"{world.name}: {best * 1e6:.1f} us per reading"


@settings(max_examples=200, deadline=None)
@given(x=st.floats(0.3, 5.7), y=st.floats(0.3, 3.7), heading=st.floats(-math.pi, math.pi),
       sensor=st.integers(0, 5))
def test_no_reading_is_nearer_than_the_nearest_surface(x, y, heading, sensor):
    room = load_world(scenario_path("room"))
    theta = heading + math.radians(SONAR.angles_deg[sensor])
    sx, sy = x + MOUNT_M * math.cos(theta), y + MOUNT_M * math.sin(theta)
    clearance = room.clearance(sx, sy)
    reading = SONAR.read(room, x, y, heading, sensor)
    if reading is not None and clearance > SONAR.min_range_m:
        assert reading >= clearance - 1e-9


def test_culling_never_changes_a_reading():
    from sim_device.sonar_model import _geometry, _nearest_echo
    rng = random.Random(0)
    clutter = _world(circle=[_circle(1.0 + 0.4 * i, 0.6 * ((i % 3) - 1), 0.1) for i in range(12)],
                     polygon=[{"points": [[x, 1.5], [x + 0.3, 1.5], [x + 0.3, 1.8], [x, 1.8]]}
                              for x in (0.5, 1.5)])
    for world in (clutter, load_world(scenario_path("room"))):
        geo = _geometry(world)
        for _ in range(1500):
            x, y, theta = rng.uniform(-1, 6), rng.uniform(-1, 4), rng.uniform(-math.pi, math.pi)
            c, s = math.cos(theta), math.sin(theta)
            sx, sy = x + MOUNT_M * c, y + MOUNT_M * s
            rays = [(c * co - s * so, s * co + c * so) for co, so in SONAR._offsets]
            circles, inside = [], False
            for cx, cy, r, r2 in geo.circles:
                wx, wy = cx - sx, cy - sy
                dist = math.hypot(wx, wy)
                inside |= dist <= r
                circles.append((wx, wy, r, r2, dist * dist - r2))
                if dist - r <= SONAR.max_range_m and wx * c + wy * s >= (SONAR._offsets[0][0] - 1e-12) * dist:
                    rays.append((wx / dist, wy / dist))
            segs = [(seg[0] - sx, seg[1] - sy) + seg[4:7] for seg in geo.segments]
            brute = 0.0 if inside else _nearest_echo(rays, segs, circles, SONAR._cos_max)
            fast = SONAR._cast(geo, x, y, theta)
            assert min(fast, 9.0) == min(brute, 9.0) or (fast > 3.0 and brute > 3.0)
