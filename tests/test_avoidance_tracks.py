"""Avoidance on every kind of track, judged by the ground truth: straight layouts that need room, a drawn curve, a closed and a self-crossing track, an obstacle at the start."""
import math

import numpy as np
import pytest

import sim_device
from host.control.config import load_controller_config
from host.eval.avoidance_runs import rows_at_rejoins
from host.planner import trajectory as tr
from host.planner.path_geometry import PathIndex
from host.planner.references import load_reference
from host.robot import load_robot
from host.run import RunSpec, run

sim_device.register()
ROBOT, CFG = load_robot(), load_controller_config()
HAND_DRAWN = "scenarios/trajectories/hand_drawn.csv"
AWAY_M = 0.9  # track points this far from every obstacle lie outside any detour: the robot follows them
SKIPPED_M = 0.05  # a track point not passed this close was skipped (a chord across a curve is tens of cm)


def world(tmp_path, circles):
    """A world file on open floor with the robot at the origin facing +x and these (x, y, radius) circles."""
    lines = ['name = "case"', 'description = "a seeded avoidance case"', "[start]", "x_m = 0.0", "y_m = 0.0",
             "heading_deg = 0.0"]
    for x, y, r in circles:
        lines += ["[[circle]]", f"x_m = {x:.3f}", f"y_m = {y:.3f}", f"radius_m = {r:.3f}"]
    path = tmp_path / "case.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def on_track(reference, *at):
    """Circles placed on (or beside) a track by arc length: (s, offset to the left, radius)."""
    index = PathIndex(reference.xy)
    return [(*index.point_at(s, n), r) for s, n, r in at]


def outcome(tmp_path, circles, reference, seed, speed, accel=None):
    """The run and what the robot truly did: contacts, clearance, arrival, rejoin errors, track followed."""
    spec = RunSpec(ROBOT, CFG, f"emu://{world(tmp_path, circles)}?seed={seed}", reference=reference,
                   speed_m_s=speed, avoid=True, planner_speed_m_s=speed, planner_accel_m_s2=accel)
    result = run(spec)
    rows, planner = result.record.rows, result.planner
    truth = np.array([(r["true_x_m"], r["true_y_m"]) for r in rows])
    track = PathIndex(result.path)
    rejoins = [track.distances([(r["true_x_m"], r["true_y_m"])])[0] for r in rows_at_rejoins(rows, planner.events)]
    # Every point of the track away from the obstacles (outside the detours) was passed.
    away = [p for p in result.path if all(math.dist(p, c[:2]) > AWAY_M + c[2] for c in circles)]
    missed = [p for p in away if np.hypot(*(truth - p).T).min() > SKIPPED_M]
    return dict(collisions=result.emulator.collisions, clearance_m=min(r["clearance_m"] for r in rows),
                end_m=math.dist(truth[-1], result.path[-1]), stopped=planner.stopped, rejoins_m=rejoins,
                kinds=[e.kind for e in planner.events], skipped=len(missed), away=len(away))


def assert_passed(o, clearance_m=0.05, rejoin_m=0.02):
    assert o["collisions"] == 0 and o["clearance_m"] >= clearance_m, o
    assert o["stopped"] is None and o["end_m"] <= 0.03, o  # arrived: truly within 3 cm of the end
    assert o["rejoins_m"] and max(o["rejoins_m"]) <= rejoin_m, o
    assert o["skipped"] == 0, o


def line(speed=0.5):
    return tr.line(4.0, speed, ROBOT.limits.max_accel_m_s2, step_m=0.1)


@pytest.mark.parametrize("circles, seed", [
    ([(2.0, 0.0, 0.30)], 1),                      # "would leave the track by 0.82-0.96 m": it has room
    ([(2.0, 0.0, 0.40)], 1),
    ([(1.5, 0.0, 0.15), (2.1, 0.0, 0.15)], 1),    # two obstacles 0.6 m apart, on the line
    ([(1.5, 0.1, 0.15), (2.1, -0.1, 0.15)], 1),   # and either side of it: one detour round both
    ([(2.0, 0.3, 0.15)], 1),                      # beside the track
])
def test_straight_track_layouts_that_need_room_are_passed(tmp_path, circles, seed):
    accel = ROBOT.limits.max_accel_m_s2
    assert_passed(outcome(tmp_path, circles, line(), seed, 0.5, accel))


def test_an_obstacle_half_a_metre_after_the_start_is_looked_at_then_passed(tmp_path):
    # Before, "too close to pass" after 2 cm of travel; a kiwi robot can move sideways from standstill.
    o = outcome(tmp_path, [(0.5, 0.0, 0.15)], line(), 1, 0.5, ROBOT.limits.max_accel_m_s2)
    assert_passed(o)
    assert o["kinds"][:3] == ["look", "swept", "detour"], o


def test_an_obstacle_on_the_track_at_the_start_is_stepped_round_from_standstill(tmp_path):
    # Its near side 6.6 cm ahead of the robot's disc: the sweep at rest, then a sideways first step.
    o = outcome(tmp_path, [(0.45, 0.0, 0.15)], line(), 3, 0.5, ROBOT.limits.max_accel_m_s2)
    assert_passed(o, clearance_m=0.04)
    assert o["kinds"][:3] == ["look", "swept", "detour"], o


@pytest.mark.parametrize("speed, seed", [(0.5, 1), (0.3, 2)])
def test_the_hand_drawn_stroke_is_followed_round_two_obstacles_on_its_curves(tmp_path, speed, seed):
    # Both on its tightest bends (radius of curvature 0.22 m), at kiwi run's acceleration.
    reference = load_reference(HAND_DRAWN, speed, ROBOT)
    o = outcome(tmp_path, on_track(reference, (1.2, 0.0, 0.15), (2.3, 0.0, 0.15)), HAND_DRAWN, seed, speed)
    assert_passed(o, rejoin_m=0.03)


def test_a_closed_track_is_followed_by_arc_length_round_obstacles_near_its_start_and_its_end(tmp_path):
    # The ellipse ends where it starts: located over the whole path, the obstacle 0.7 m before the
    # end was taken for one just after the start ("no room to detour before the end of the track").
    reference = load_reference("ellipse", 0.3, ROBOT)
    o = outcome(tmp_path, on_track(reference, (0.8, 0.0, 0.15), (4.4, 0.0, 0.15)), "ellipse", 1, 0.3)
    assert_passed(o, rejoin_m=0.03)


def test_a_self_crossing_track_keeps_to_its_branch_round_an_obstacle_after_the_crossing(tmp_path):
    # The figure eight crosses itself where it starts; the obstacle lies 0.55 m past the crossing,
    # where the first branch passes 0.5 m from it.
    reference = load_reference("figure8", 0.3, ROBOT)
    o = outcome(tmp_path, on_track(reference, (3.6, 0.0, 0.15)), "figure8", 1, 0.3)
    assert_passed(o, rejoin_m=0.03)


def test_progress_along_a_figure_eight_stays_on_its_branch_through_the_crossing():
    reference = load_reference("figure8", 0.3, ROBOT)
    index = PathIndex(reference.xy)
    s_seen = [index.progress(index.point_at(s, 0.02)) for s in np.arange(0.0, index.length_m, 0.01)]
    assert all(b >= a - 1e-9 for a, b in zip(s_seen, s_seen[1:]))
    assert s_seen[-1] == pytest.approx(index.length_m, abs=0.02)


def test_a_start_whose_way_ahead_no_sensor_looks_along_is_looked_round_first(tmp_path):
    # The figure eight leaves at 45 degrees, between the sensors at 0 and 60: an obstacle 0.6 m
    # along it, 0.22 m from the robot's disc, was first echoed 6 cm away and driven into.
    reference = load_reference("figure8", 0.3, ROBOT)
    o = outcome(tmp_path, on_track(reference, (0.6, 0.0, 0.15)), "figure8", 1, 0.3)
    assert_passed(o, rejoin_m=0.03)
    assert o["kinds"][:2] == ["look", "swept"], o
