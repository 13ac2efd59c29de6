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
from host.world.load import load_world, scenario_path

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
    assert r["clearance_cm"] > 0


# Every seeded world below has a way past (open floor, 1-3 discs of radius <= 0.20 m within
# 0.25 m of the line, 1.1 m or more apart) and every one has a disc on the robot's corridor
# (|y| < radius + the robot's 0.234 m): a run that arrives without contact detoured. These fail
# today, each for a reason docs/avoidance.md gives, and are kept so that a fix shows.
KNOWN_STOPS_NOMINAL = {7: "an obstacle 0.45 m before the end: its estimate's keep-out covers the end"}
KNOWN_STOPS_DISTURBED = {180: "the last obstacle's estimate's keep-out covers the end",
                         197: "an echo beside the detour read as blocking it"}


def _seeds(seeds, known):
    return [pytest.param(s, marks=pytest.mark.xfail(reason=known[s], strict=True)) if s in known else s for s in seeds]


# 179 touched with the sonars pinged in turn: the second obstacle stayed in the blind gap at 30
# degrees for the whole return from the first detour (docs/avoidance.md).
@pytest.mark.parametrize("seed", [*range(1, 13), 74, 179])
def test_seeded_random_obstacles_never_collide(seed, tmp_path):
    _outcome_is_safe(avoidance_run(random_world(tmp_path, seed), seed, False, ROBOT, CFG))


@pytest.mark.parametrize("seed", _seeds([*range(1, 13), 74, 179], KNOWN_STOPS_NOMINAL))
def test_seeded_random_worlds_are_passed_and_the_robot_truly_arrives(seed, tmp_path):
    r = avoidance_run(random_world(tmp_path, seed), seed, False, ROBOT, CFG)
    assert r["stopped"] is None and r["arrived"], (r["stopped"], r["end_error_cm"])
    assert r["detours"] >= 1 and max(r["rejoin_cm"]) <= 3.0


# 28, 34, 43 and 74 touched before: an obstacle known but no longer echoing after a rejoin, a late
# widening the weak motor could not follow, a detour turning back across the obstacle's far side;
# 90 and 160 a detour merged around a single far echo; 180 an obstacle left alone beside the one
# being passed; 115 and 197 late sightings with the sonars pinged in turn.
DISTURBED_SEEDS = [*range(1, 7), 28, 34, 43, 74, 90, 115, 160, 180, 197]


@pytest.mark.parametrize("seed", DISTURBED_SEEDS)
def test_seeded_random_obstacles_under_the_combined_disturbances_never_collide(seed, tmp_path):
    _outcome_is_safe(avoidance_run(random_world(tmp_path, seed), seed, True, ROBOT, CFG))


# On open floor the 3 % wheel slip is not observable (odometry alone): the run ends where
# odometry has the end, 10-13 cm short of the true one (docs/avoidance.md), never a stop.
@pytest.mark.parametrize("seed", _seeds(DISTURBED_SEEDS, KNOWN_STOPS_DISTURBED))
def test_seeded_random_worlds_are_passed_under_the_combined_disturbances(seed, tmp_path):
    r = avoidance_run(random_world(tmp_path, seed), seed, True, ROBOT, CFG)
    assert r["stopped"] is None and r["ended_without_stop"], r["stopped"]
    assert r["end_error_cm"] <= 15.0 and r["detours"] >= 1


@pytest.mark.parametrize("world", ["corridor", "room", "wall_gap"])
def test_walled_worlds_never_collide(world):
    _outcome_is_safe(avoidance_run(world, 1, False, ROBOT, CFG))


# A way past exists in both (the corridor's 0.8 m gap beside its box, the room's floor round its
# pillar), but without a map the sonars' discs make the box and the wall beyond it look like one
# large obstacle, and with the room's walls known the pillar's estimate needs a wider detour than
# the planner reaches: both end in safe stops today (docs/avoidance.md).
@pytest.mark.parametrize("world", [pytest.param(w, marks=pytest.mark.xfail(reason="the obstacle's estimate too large",
                                                                             strict=True)) for w in ("corridor", "room")])
def test_walled_worlds_with_a_way_past_are_passed(world):
    r = avoidance_run(world, 1, False, ROBOT, CFG, room=load_world(scenario_path(world)))
    assert r["stopped"] is None and r["arrived"], r["stopped"]


@pytest.mark.parametrize("mapped", [False, True])
def test_a_wall_across_the_track_ends_in_a_safe_stop_with_its_reason(mapped):
    # Known, the wall's echoes are the wall's and no detour can go round it: the robot stops short
    # of where the track meets it (it drove into it before); unknown, the sonars find it.
    r = avoidance_run("wall_gap", 1, False, ROBOT, CFG, room=load_world(scenario_path("wall_gap")) if mapped else None)
    _outcome_is_safe(r)
    assert not r["arrived"] and r["clearance_cm"] >= 5.0
    assert ("mapped wall" if mapped else "blocked") in r["stopped"]


@pytest.mark.parametrize("offset_m", [0.12, -0.12])
def test_the_detour_passes_on_the_side_away_from_the_obstacles_offset(offset_m, tmp_path):
    # An obstacle 12 cm to one side of the line is passed on the other: the short way round
    # (docs/avoidance.md, the side rule). The robot's true position abeam the obstacle says which.
    world = tmp_path / "offset.toml"
    world.write_text(f'name = "offset"\ndescription = "one obstacle beside the line"\n[start]\nx_m = 0.0\ny_m = 0.0\nheading_deg = 0.0\n'
                     f'[[circle]]\nx_m = 2.0\ny_m = {offset_m}\nradius_m = 0.15\n')
    r = avoidance_run(world, 1, False, ROBOT, CFG)
    _outcome_is_safe(r)
    abeam = min(r["record"].rows, key=lambda row: abs(row["true_x_m"] - 2.0))
    assert r["arrived"] and abeam["true_y_m"] * offset_m < 0, abeam["true_y_m"]
    assert abs(abeam["true_y_m"] - offset_m) >= 0.15 + ROBOT.body.radius_m + 0.05
