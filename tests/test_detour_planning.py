"""The avoidance planner's decisions on synthetic obstacles, and the detour's shape when re-planned late."""
import math

import numpy as np
import pytest

from host.control.config import load_controller_config
from host.planner.avoidance import AvoidancePlanner
from host.planner.detour import MIN_BLEND_M, detour_lateral, detour_offsets
from host.planner.obstacles import Obstacle
from host.robot import load_robot

ROBOT, CFG = load_robot(), load_controller_config()
TRACK = [(0.1 * i, 0.0) for i in range(41)]  # the paper's 4 m line


def planner():
    return AvoidancePlanner(ROBOT, CFG, TRACK, 0.5, ROBOT.limits.max_accel_m_s2)


def seen(x_m, y_m, radius_m, from_x_m):
    """An obstacle as the forward sonar saw it from (from_x_m, 0): echo points on its near side."""
    o = Obstacle(assumed_radius_m=radius_m)
    for dy in (-0.05, 0.0, 0.05):
        o.add((x_m - radius_m, y_m + dy), (from_x_m, 0.0))
    return o


@pytest.mark.parametrize("sonar_m, mode", [(0.5, "detour"), (0.2, "stopped")])
def test_an_echo_is_taken_at_its_distance_in_metres(sonar_m, mode):
    # Sensor 0 looks along the motion: 0.5 m ahead of the ring is inside the safety distance (a
    # detour), 0.2 m inside the stop distance (too close to pass).
    p = planner()
    p.update(0.8, (0.7, 0.0, 0.0), 0, sonar_m, True)
    assert p.latest[0] == sonar_m
    assert p.hits[-1] == pytest.approx((0.7 + p.mount + sonar_m, 0.0))
    assert p.mode == mode
    if mode == "stopped":
        assert f"obstacle {sonar_m:.2f} m ahead" in p.stopped


def test_a_known_obstacle_is_avoided_without_another_echo():
    # Met after a rejoin, it lies between the cones: every reading is empty, yet it is avoided.
    p = planner()
    p.obstacles.append(seen(1.6, 0.1, 0.15, 0.2))
    pose = (0.7, 0.0, 0.0)  # its near side 0.75 m ahead: within the safety distance
    for k in range(6):
        p.update(0.8 + 0.03 * k, pose, k, None, True)
    assert p.mode == "detour"
    assert [e.kind for e in p.events] == ["detour"]


def test_without_an_echo_a_known_obstacle_is_avoided_a_ping_cycle_inside_the_safety_distance():
    # The safety distance is counted from the sonar ring: 0.70 + 0.175 m. An echo ahead acts at
    # once; without one the planner waits a ping cycle (0.09 m at 0.5 m/s) more.
    p = planner()
    reach = p.safety + p.mount
    p.obstacles.append(seen(1.6, 0.1, 0.15, 0.2))
    near_side = 1.6 - p.obstacles[0].radius_m
    for k, ahead in enumerate((reach - 0.03, reach - p._ping_cycle_m - 0.01)):
        p.update(0.8 + 0.03 * k, (near_side - ahead, 0.0, 0.0), k, None, True)
        assert p.mode == ("track" if k == 0 else "detour"), (k, ahead)


def test_a_known_obstacle_still_beyond_the_safety_distance_waits():
    p = planner()
    p.obstacles.append(seen(2.6, 0.1, 0.15, 0.2))
    for k in range(6):
        p.update(0.8 + 0.03 * k, (0.4, 0.0, 0.0), k, None, True)
    assert p.mode == "track" and not p.events


def test_a_detour_wider_than_allowed_is_a_safe_stop_with_its_reason():
    p = planner()
    p.obstacles.append(seen(1.6, 0.0, 0.9, 0.2))  # needs 0.9 + 0.234 + 0.1 m beside it, more than 1.2
    for k in range(6):
        p.update(0.8 + 0.03 * k, (0.4, 0.0, 0.0), k, None, True)
    assert p.mode == "stopped"
    assert "max_offset_m" in p.stopped and "blocked" in p.stopped


def test_a_late_widening_leads_a_robot_at_its_limit_out_from_where_it_is():
    # The shape widened beneath the robot: restarted on it, the path would step 0.2 m sideways.
    args = (1.84, 3.22, 2.6, 0.64, 1.69, 0.0)
    keep_clear = (2.6, 0.0, 0.25 + 0.234 + 0.025)
    stepped = detour_lateral(*args, widening=True, keep_clear=keep_clear, n_reference=0.0, blend_jump=False)
    led = detour_lateral(*args, widening=True, keep_clear=keep_clear, n_reference=0.0, blend_jump=True)
    assert stepped[0][1] > 0.2
    assert led[0][1] == 0.0
    # It is on the wider shape again before the obstacle's reach, at most a blend later.
    s, n = np.array(led).T
    s_w, n_w = np.array(stepped).T
    reach = keep_clear[0] - keep_clear[2]
    on_shape = s >= args[0] + max(MIN_BLEND_M, min(0.3, reach - args[0]))
    assert np.allclose(n[on_shape], n_w[on_shape])
    # From where the robot or its reference is, whichever is further out.
    led_ref = detour_lateral(*args, widening=True, keep_clear=keep_clear, n_reference=0.05, blend_jump=True)
    assert led_ref[0][1] == pytest.approx(0.05)
    # A small step, well before the obstacle's reach, is caught up: the path starts on the shape.
    early_args = (2.0, 4.2, 3.4, 0.64, 1.9, 0.0)
    far = (3.4, 0.0, keep_clear[2])
    early = detour_lateral(*early_args, widening=True, keep_clear=far, n_reference=0.0, blend_jump=True)
    assert early[0][1] > 0.02
    assert early == detour_lateral(*early_args, widening=True, keep_clear=far, n_reference=0.0, blend_jump=False)


def test_the_path_stays_out_of_the_obstacles_grown_disc_beyond_the_blend():
    # A short detour, planned late: its descent would cross the far side of the grown disc.
    s_obs, n_obs, radius = 2.6, 0.034, 0.27 + 0.234 + 0.025
    plain = detour_offsets(2.33, 3.22, s_obs, 0.69)
    inside = [(s, n) for s, n in plain if abs(s - s_obs) < radius
              and n < n_obs + math.sqrt(radius ** 2 - (s - s_obs) ** 2) - 1e-9]
    assert inside  # the plain shape does cross it
    kept = detour_lateral(2.33, 3.22, s_obs, 0.69, 2.0, 0.69, widening=True, keep_clear=(s_obs, n_obs, radius),
                          n_reference=0.69, blend_jump=False)
    for s, n in kept:
        if abs(s - s_obs) < radius:
            assert n >= n_obs + math.sqrt(radius ** 2 - (s - s_obs) ** 2) - 1e-9
    assert kept[-1][1] == 0.0  # and still rejoins the track


def test_on_a_dense_track_the_detour_starts_where_the_robot_is():
    # A cloud route has a point every 2 cm: a search near a stale hint would find the robot 60
    # segments from the start, not where it is.
    dense = [(0.02 * i, 0.0) for i in range(201)]
    p = AvoidancePlanner(ROBOT, CFG, dense, 0.5, ROBOT.limits.max_accel_m_s2)
    p.obstacles.append(seen(2.9, 0.0, 0.15, 1.0))
    x = 0.0
    while p.mode == "track" and x < 2.5:
        x += 0.015
        p.update(x / 0.5, (x, 0.0, 0.0), int(x / 0.015) % 6, None, True)
    assert p.mode == "detour" and x > 1.9
    # From the robot or its reference, whichever is further back (here the reference, by 0.13 m).
    assert abs(p._offsets[0][0] - min(x, p.track.locate((p.reference(x / 0.5).x_m, 0.0))[0])) < 0.02



def test_where_the_grown_disc_holds_the_path_up_the_rejoin_moves_on():
    # Held up by the circle to just before its rejoin, the path would drop steeply onto the track,
    # which the robot overshoots; with track left, the rejoin moves on and the drop is gentler.
    # The obstacle late in the bump, as when a widening comes once the robot is near it.
    s_obs, n_obs, radius = 2.9, 0.034, 0.27 + 0.234 + 0.025
    args = (2.0, s_obs + 0.27 + 0.35, s_obs, 0.69, 1.5, 0.69)
    kw = dict(widening=True, keep_clear=(s_obs, n_obs, radius), n_reference=0.69, blend_jump=False)
    held, moved = detour_lateral(*args, **kw), detour_lateral(*args, **kw, s_end_max=4.0)
    steepest = [max(abs(b[1] - a[1]) / (b[0] - a[0]) for a, b in zip(p, p[1:]) if a[0] > s_obs) for p in (held, moved)]
    assert moved[-1][0] > held[-1][0] and moved[-1][1] == 0.0
    assert steepest[1] < 0.8 * steepest[0]
    for s, n in moved:  # still outside the circle
        if abs(s - s_obs) < radius and s > 2.0 + 0.3:
            assert n >= n_obs + math.sqrt(radius ** 2 - (s - s_obs) ** 2) - 1e-9


def test_a_slalom_from_beside_an_obstacle_crosses_over_only_beyond_it():
    # Passing an obstacle on one side, the robot meets the next on that side: the detour to the
    # other side starts beside the first, and its rise would cut across the first's far side.
    s_p, n_p, radius = 1.43, 0.11, 0.26 + 0.234 + 0.05   # the one being passed, in the new frame
    args = (1.77, 3.35, 2.7, 0.47, 2.0, -0.28)
    free = detour_lateral(*args, widening=False)
    kept = detour_lateral(*args, widening=False, keep_below=(s_p, n_p, radius))
    def inside(path):
        return [s for s, n in path if abs(s - s_p) < radius and n > n_p - math.sqrt(radius ** 2 - (s - s_p) ** 2) + 1e-9]
    assert inside(free) and not inside(kept)
    assert kept[-1] == free[-1] and all(k[1] <= f[1] for k, f in zip(kept, free))  # only ever further from it


def test_a_far_echo_across_its_cone_is_explained_by_the_obstacle_it_came_from():
    o = Obstacle(assumed_radius_m=0.15)
    o.add((1.85, 0.0), (0.0, 0.0))  # centre fitted at (2.0, 0.0)
    aside = (1.85 * math.cos(math.radians(8)), 1.85 * math.sin(math.radians(8)))
    assert not o.near(aside, 0.15)        # 0.31 m from the centre: too far to join by distance
    assert o.explains(aside, (0.0, 0.0), 0.15)  # but its range and cone fit the disc
    short = (1.5 * math.cos(math.radians(8)), 1.5 * math.sin(math.radians(8)))
    assert not o.explains(short, (0.0, 0.0), 0.15)   # nearer than the disc's near side
    wide = (1.85 * math.cos(math.radians(15)), 1.85 * math.sin(math.radians(15)))
    assert not o.explains(wide, (0.0, 0.0), 0.15)    # the disc lies outside that cone


def test_a_robot_once_at_its_wheels_limit_comes_down_behind_an_obstacle_further_from_it():
    # A large estimate and a short rejoin: the descent behind the obstacle is where the path comes
    # nearest. A robot whose reference clock has once slowed (a weak motor) keeps half the margin
    # there, not a quarter; the rejoin moves on for it.
    paths = {}
    for limited in (False, True):
        p = planner()
        obstacle = seen(1.6, 0.05, 0.25, 0.2)
        p.obstacles.append(obstacle)
        if limited:
            p.clock_rate = 0.9
            p.update(0.7, (0.6, 0.0, 0.0), None, None, False)
            p.clock_rate = 1.0  # caught up again: it stays a robot that reached its limit
        for k in range(8):
            p.update(0.8 + 0.03 * k, (0.7, 0.0, 0.0), k, None, True)
        assert p.mode == "detour" and p.wheels_limited == limited
        behind = [math.dist(q, (obstacle.x_m, obstacle.y_m)) - obstacle.radius_m - p.r_robot
                  for q in p.planned_path if q[0] > obstacle.x_m]
        paths[limited] = (min(behind), p._detour_end_s)
    (nominal, nominal_end), (limited, limited_end) = paths[False], paths[True]
    assert nominal >= 0.25 * CFG["avoidance.margin_m"] - 1e-3 and nominal < 0.5 * CFG["avoidance.margin_m"]
    assert limited >= 0.5 * CFG["avoidance.margin_m"] - 1e-3
    assert limited_end > nominal_end


@pytest.mark.parametrize("left_m, right_m, side", [
    (None, None, 1),     # open floor: both free, the left
    (1.69, 1.73, 1),     # walls 1.5 m either side: beyond any detour's reach, as free as open floor
    (1.73, None, 1),
    (0.9, 1.7, -1),      # something within reach on the left: the right
    (1.7, 0.9, 1),
])
def test_the_sensor_pairs_choose_the_side_only_within_a_detours_reach(left_m, right_m, side):
    """An obstacle on the line: the paper's comparison of the sensors 60 degrees either side of
    the motion, counting what lies beyond the widest detour's reach as free (a room's walls once
    picked the side the obstacle truly leant to, and that detour then widened past its limit)."""
    p = planner()
    p._heading = 0.0
    obstacle = seen(1.6, 0.0, 0.15, 0.2)
    left, right = p._sensor_towards(math.radians(60)), p._sensor_towards(math.radians(-60))
    p.latest[left], p.latest[right] = left_m, right_m
    assert p._choose_side(obstacle, 0.0) == side


@pytest.mark.parametrize("x_m, ends_beside", [(3.75, True), (2.0, False)])
def test_a_detour_that_cannot_rejoin_before_the_end_is_a_safe_stop_there(x_m, ends_beside):
    """An obstacle whose keep-out covers the end of the track: its detour avoids it but cannot come
    back to the line, so where the detour ends the run ends in a safe stop with that reason, not
    in a rejoin 0.3 m beside the end (a random world counted it an arrival). Mid-track, it rejoins."""
    p = planner()
    p.obstacles.append(seen(x_m, 0.0, 0.15, x_m - 1.5))
    start = x_m - 0.15 - p.safety - p.mount + 0.12  # inside the safety distance by more than a ping cycle
    t = 1.0
    for k in range(3):
        p.update(t, (start, 0.0, 0.0), k, None, True)
        t += 0.015
    assert p.mode == "detour"
    assert (p._ends_beside is not None) == ends_beside
    for x, y in p.planned_path:
        p.update(t, (x, y, 0.0), None, None, False)
        t += 0.015
        if p.mode != "detour":
            break
    kinds = [e.kind for e in p.events]
    if ends_beside:
        assert kinds[-1] == "stop" and "within the keep-out" in p.stopped and "rejoined" not in kinds
    else:
        assert "rejoined" in kinds and p.stopped is None


def test_an_obstacle_at_the_spans_end_keeps_the_shape_within_twice_its_offset():
    """A wall's echo beyond the end of the track lies abeam the span's very end, where the bump is
    nil: scaled by that height the shape ran out 116 km (room/nominal seed 26 drove into the wall)."""
    for s_obs in (4.0, 4.5, 3.0):
        n = np.array([p[1] for p in detour_lateral(3.0, 4.0, s_obs, 0.3, 2.9, 0.0, widening=False)])
        assert np.all(np.isfinite(n)) and np.max(np.abs(n)) <= 2 * 0.3 + 1e-9


def test_a_planned_point_beyond_the_planners_reach_is_a_safe_stop(monkeypatch):
    """Whatever the shape's arithmetic, a detour reaching beyond max_offset_m and its allowance is
    not followed: a safe stop with its reason, the reference held where the robot is."""
    import host.planner.avoidance as avoidance

    def runaway(s_start, s_end, *args, **kwargs):
        return [(s_start, 0.0), ((s_start + s_end) / 2, 1.0e5), (s_end, 0.0)]

    monkeypatch.setattr(avoidance, "detour_lateral", runaway)
    p = planner()
    p.obstacles.append(seen(1.6, 0.1, 0.15, 0.2))
    for k in range(6):
        p.update(0.8 + 0.03 * k, (0.7, 0.0, 0.0), k, None, True)
    assert p.mode == "stopped" and "beyond the planner's reach" in p.stopped
    ref = p.reference(2.0)
    assert math.hypot(ref.x_m - 0.7, ref.y_m) < 1e-6


def test_a_wall_met_obliquely_is_told_by_its_nearest_point_across_the_cone():
    """A sonar answers with the nearest surface in its cone: looking 45 degrees off a wall's
    normal from 1.5 m, the echo comes from the cone's edge, and placed on the axis it lies 0.12 m
    short of the wall, beyond the map's tolerance; the cone's nearest wall tells it is the wall's."""
    from host.planner.obstacles import CONE_HALF_TAN, echo_point
    from host.planner.room import WALL_ECHO_M, Walls

    walls = Walls([(-5.0, 1.5, 5.0, 1.5)])
    half = math.atan(CONE_HALF_TAN)
    angle = math.radians(45)  # 45 degrees off the wall's normal
    nearest = 1.5 / math.sin(angle + half)  # along the cone's edge nearer the normal
    point, origin = echo_point((0.0, 0.0, angle), 0.0, 0.0, nearest)
    assert not walls.near(point) and 1.5 - point[1] > WALL_ECHO_M
    assert walls.echoed(origin, angle, nearest, half)
    assert not walls.echoed(origin, angle, nearest - 0.5, half)  # something in front of the wall


@pytest.mark.parametrize("short_m, passes", [(0.03, True), (0.08, False)])
def test_a_room_short_of_the_whole_margin_by_less_than_half_of_it_is_passed_as_wide_as_it_allows(short_m, passes):
    """A wall beside the obstacle leaves short_m less than the whole margin: within half of it (the
    issue's 5 cm kept at the obstacle and at the wall) the detour passes at the room's width; beyond
    that, a safe stop with its reason."""
    probe = planner()
    o = seen(1.6, 0.1, 0.15, 0.2)
    need = probe._need(o, -1)  # passed on the right, away from its offset
    clear = probe.r_robot + probe.margin / 2
    wall_y = -(need - short_m + clear)
    left_y = probe._need(o, 1) - short_m + clear  # as short on the left: the side stays the right
    p = AvoidancePlanner(ROBOT, CFG, TRACK, 0.5, ROBOT.limits.max_accel_m_s2,
                         walls=[(-1.0, wall_y, 5.0, wall_y), (-1.0, left_y, 5.0, left_y)])
    p.obstacles.append(seen(1.6, 0.1, 0.15, 0.2))
    for k in range(6):
        p.update(0.8 + 0.03 * k, (0.7, 0.0, 0.0), k, None, True)
    if passes:
        detour = next(e for e in p.events if e.kind == "detour")
        assert p.mode == "detour" and detour.detail["side"] == "right"
        assert detour.detail["lateral_offset_m"] == pytest.approx(need - short_m, abs=1e-3)
        assert min(y for _, y in p.planned_path) > wall_y + clear - 1e-6
    else:
        assert p.mode == "stopped" and "room's walls" in p.stopped
