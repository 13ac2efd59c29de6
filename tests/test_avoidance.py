"""Avoidance on the paper's two-obstacle scenario, on other worlds and seeded random ones, and the detour's geometry."""
import math

import pytest

import sim_device
from host.control.config import load_controller_config
from host.eval.avoidance_runs import avoidance_run, random_world, rows_at_rejoins
from host.planner import trajectory as tr
from host.planner.detour import detour_offsets
from host.robot import load_robot
from host.run import RunSpec, run

sim_device.register()
ROBOT, CFG = load_robot(), load_controller_config()


def run_world(path, seed=1, length=4.0, speed=0.5):
    accel = ROBOT.limits.max_accel_m_s2
    outcome = run(RunSpec(ROBOT, CFG, f"emu://{path}?seed={seed}", reference=tr.line(length, speed, accel, step_m=0.1),
                          avoid=True, planner_speed_m_s=speed, planner_accel_m_s2=accel))
    return outcome.emulator, outcome.record, outcome.planner


def test_the_paper_scenario_passes_both_obstacles_and_returns_to_the_line():
    emu, record, planner = run_world("two_obstacles")
    assert emu.collisions == 0
    assert min(r["clearance_m"] for r in record.rows) >= 0.05
    assert [e.kind for e in planner.events if e.kind != "widen"] == ["detour", "rejoined", "detour", "rejoined"]
    rejoins = [abs(r["true_y_m"]) for r in rows_at_rejoins(record.rows, planner.events)]
    assert len(rejoins) == 2 and max(rejoins) <= 0.02
    end = record.rows[-1]
    assert math.dist((end["true_x_m"], end["true_y_m"]), (4.0, 0.0)) <= 0.03


def test_the_detour_leaves_and_rejoins_tangentially_and_clears_the_obstacle():
    offsets = detour_offsets(0.0, 1.6, 1.0, 0.5)
    s = [p[0] for p in offsets]
    n = [p[1] for p in offsets]
    assert abs(n[0]) < 1e-9 and abs(n[-1]) < 1e-9
    # It leaves the track at under 50 degrees, where a half-ellipse leaves at 90.
    assert math.degrees(math.atan2(n[1] - n[0], s[1] - s[0])) < 50
    abeam = min(range(len(s)), key=lambda i: abs(s[i] - 1.0))
    assert n[abeam] == pytest.approx(0.5, abs=0.01)


def _outcome_is_safe(r) -> None:
    assert r["collisions"] == 0, r["stopped"]
    # An arrival (the truth within 3 cm of the end), a safe stop with its reason, or, on open floor
    # under the wheel slip, the track's end as odometry has it (10-12 cm short of the true one).
    assert r["arrived"] or r["stopped"] or r["ended_without_stop"], r["events"]


# 179 touched with the sonars pinged in turn: the second obstacle stayed in the blind gap at 30
# degrees for the whole return from the first detour (docs/avoidance.md).
@pytest.mark.parametrize("seed", [*range(1, 13), 74, 179])
def test_seeded_random_obstacles_never_collide(seed, tmp_path):
    r = avoidance_run(random_world(tmp_path, seed), seed, False, ROBOT, CFG)
    _outcome_is_safe(r)
    assert r["clearance_cm"] > 0


# 28, 34, 43 and 74 touched before: an obstacle known but no longer echoing after a rejoin, a late
# widening the weak motor could not follow, a detour turning back across the obstacle's far side;
# 90 and 160 a detour merged around a single far echo; 180 an obstacle left alone beside the one
# being passed; 115 and 197 late sightings with the sonars pinged in turn.
@pytest.mark.parametrize("seed", [*range(1, 7), 28, 34, 43, 74, 90, 115, 160, 180, 197])
def test_seeded_random_obstacles_under_the_combined_disturbances_never_collide(seed, tmp_path):
    _outcome_is_safe(avoidance_run(random_world(tmp_path, seed), seed, True, ROBOT, CFG))


@pytest.mark.parametrize("world", ["corridor", "room", "wall_gap"])
def test_walled_worlds_end_in_arrival_or_a_safe_stop(world):
    # Without a map the sonar's discs make walls look like large obstacles: these runs may end in
    # a safe stop (the route on the cloud's map knows the walls, tests/test_cloud_run.py).
    r = avoidance_run(world, 1, False, ROBOT, CFG)
    _outcome_is_safe(r)


def test_a_wall_across_the_track_ends_in_a_safe_stop_with_its_reason():
    r = avoidance_run("wall_gap", 1, False, ROBOT, CFG)
    _outcome_is_safe(r)
    assert not r["arrived"] and ("blocked" in r["stopped"] or "too close" in r["stopped"])
