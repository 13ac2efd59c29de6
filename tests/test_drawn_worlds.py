"""The drawn-track benchmark's worlds (host/eval/drawn_worlds.py), its way-past oracle (way_past.py) and a few of its runs end to end."""
import math

import numpy as np
import pytest

from host.control.config import load_controller_config
from host.eval import drawn_benchmark, drawn_strokes, drawn_worlds
from host.eval.drawn_runs import _dense, _nearest, progress_s, skipped_stretches
from host.eval.way_past import GROWTH_M, detour_reach_m, way_past
from host.planner.drawn import load_drawn
from host.robot import load_robot

SPEED_M_S = 0.5
SEEDS = range(1, 31)


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def worlds(robot, tmp_path_factory):
    directory = tmp_path_factory.mktemp("drawn")
    return {seed: drawn_worlds.drawn_world(directory, seed, seed % 2 == 0, robot, SPEED_M_S) for seed in SEEDS}


def test_a_seed_gives_the_same_world_every_time_and_the_same_stroke_with_or_without_walls(robot, tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = drawn_worlds.drawn_world(tmp_path / "a", 7, False, robot, SPEED_M_S)
    b = drawn_worlds.drawn_world(tmp_path / "b", 7, True, robot, SPEED_M_S)
    again = drawn_worlds.drawn_world(tmp_path / "b", 7, False, robot, SPEED_M_S)
    assert a.stroke_path.read_text() == again.stroke_path.read_text() == b.stroke_path.read_text()
    assert a.circles == b.circles == again.circles and a.start_xy == b.start_xy
    assert "walls_at_bounds = true" in b.world_path.read_text() and "bounds" not in a.world_path.read_text()
    other = drawn_worlds.drawn_world(tmp_path / "a", 8, False, robot, SPEED_M_S)
    assert other.stroke_path.read_text() != a.stroke_path.read_text()


def test_strokes_are_drawn_files_within_length_and_curvature_limits_of_every_kind(worlds, robot):
    kappa_max = drawn_strokes.max_curvature_per_m(robot, SPEED_M_S)
    assert kappa_max == pytest.approx(robot.limits.max_accel_m_s2 / 2 / SPEED_M_S ** 2)
    kinds = set()
    for w in worlds.values():
        kinds.add(w.kind)
        reloaded = load_drawn(w.stroke_path, robot, SPEED_M_S)  # a user's file, as kiwi run reads it
        assert reloaded.xy == w.trajectory.xy
        assert drawn_strokes.LENGTH_RANGE_M[0] <= w.trajectory.length_m <= drawn_strokes.LENGTH_RANGE_M[1]
        # Over 20 cm the finger's 2 mm jitter is smoothed out: the bend is the curve's own.
        assert drawn_strokes.curvature_per_m(w.trajectory.xy, 0.20).max() <= 1.1 * kappa_max
        assert max(w.trajectory.v) <= SPEED_M_S + 1e-9
        track = w.track
        gap = math.dist(track[0], track[-1])
        if w.kind == "closed":
            assert gap <= drawn_strokes.CLOSED_GAP_M[1] + 0.05
        assert drawn_strokes.crosses_itself(track) == (w.kind == "crossing")
    assert kinds == set(drawn_strokes.KINDS)


def test_strokes_lie_in_the_room_with_its_margin(worlds):
    x0, x1, y0, y1 = drawn_worlds.room_bounds()
    margin = drawn_worlds.WALL_MARGIN_M - 0.02  # the finger's jitter
    for w in worlds.values():
        t = w.track
        assert (t[:, 0] >= x0 + margin).all() and (t[:, 0] <= x1 - margin).all()
        assert (t[:, 1] >= y0 + margin).all() and (t[:, 1] <= y1 - margin).all()


def test_obstacles_are_on_or_beside_the_stroke_clear_of_the_start_and_the_end(worlds, robot):
    on = beside = 0
    for w in worlds.values():
        assert drawn_worlds.OBSTACLE_COUNT[0] <= len(w.circles) <= drawn_worlds.OBSTACLE_COUNT[1]
        track, _ = _dense(w.track, 0.005)
        for x, y, r in w.circles:
            assert drawn_worlds.OBSTACLE_RADIUS_M[0] <= r <= drawn_worlds.OBSTACLE_RADIUS_M[1]
            gap = _nearest(np.array([[x, y]]), track)[0] - r  # negative: the stroke passes through it
            assert gap <= drawn_worlds.BESIDE_M + 0.01
            on, beside = on + (gap < 0), beside + (gap >= 0)
            for end in (track[0], track[-1]):
                assert math.dist((x, y), end) - r >= robot.body.radius_m + drawn_worlds.START_CLEARANCE_M - 1e-3
    assert on > 0 and beside > 0


STRAIGHT = np.stack([np.linspace(0.0, 4.0, 201), np.zeros(201)], axis=1)
DISC_M = 0.234 + GROWTH_M


def test_the_oracle_finds_no_way_through_a_wall_across_the_corridor():
    way = way_past(STRAIGHT, [], DISC_M, 1.2, walls=[(2.0, -3.0, 2.0, 3.0)])
    assert not way.exists and "the wall" in way.reason
    assert way.blocked_at_s_m == pytest.approx(2.0 - DISC_M, abs=0.03)


def test_the_oracle_finds_a_way_beside_an_obstacle_and_round_one_on_the_track():
    assert way_past(STRAIGHT, [(2.0, 0.25, 0.2)], DISC_M, 1.2).exists
    assert way_past(STRAIGHT, [(2.0, 0.0, 0.4)], DISC_M, 1.2).exists


def test_the_oracle_finds_no_way_between_two_obstacles_with_a_gap_narrower_than_the_disc():
    # 0.30 m between their surfaces, less than the 0.57 m disc; round the outside is beyond the reach.
    pair = [(2.0, 0.55, 0.4), (2.0, -0.55, 0.4)]
    way = way_past(STRAIGHT, pair, DISC_M, 1.2)
    assert not way.exists and "obstacle 1" in way.reason and "obstacle 2" in way.reason
    assert way_past(STRAIGHT, [(2.0, 0.75, 0.4), (2.0, -0.75, 0.4)], DISC_M, 1.2).exists  # a 0.7 m gap


def test_the_oracle_respects_the_room_and_names_a_goal_in_an_obstacle():
    narrow_room = (-1.0, 5.0, -0.5, 0.5)
    assert way_past(STRAIGHT, [], DISC_M, 1.2, bounds=narrow_room).exists
    way = way_past(STRAIGHT, [(2.0, 0.0, 0.3)], DISC_M, 1.2, bounds=narrow_room)
    assert not way.exists and "the wall" in way.reason and "obstacle 1" in way.reason
    end = way_past(STRAIGHT, [(4.0, 0.1, 0.1)], DISC_M, 1.2)
    assert not end.exists and "end" in end.reason


def test_the_oracle_takes_no_shortcut_between_the_ends_of_a_loop():
    t = np.linspace(0.0, 2 * math.pi - 0.2, 400)
    loop = np.stack([np.cos(t), np.sin(t)], axis=1) - [1.0, 0.0]  # starts and ends 0.2 m apart
    # A row of obstacles across the loop's bottom, 3/4 of the way round, out to the reach each side.
    across = [(-1.0, y, 0.3) for y in (-2.2, -1.6, -1.0, -0.4, 0.2)]
    way = way_past(loop, across, DISC_M, 1.2)
    assert not way.exists and math.pi < way.blocked_at_s_m < 1.5 * math.pi
    assert way_past(loop, across[2:3], DISC_M, 1.2).exists


def test_the_reach_is_the_planners_offset_cap_widened():
    cfg = load_controller_config()
    assert detour_reach_m(cfg) == pytest.approx(cfg["avoidance.max_offset_m"] + 0.40)


def test_a_stretch_the_robot_never_came_near_outside_a_detour_is_skipped():
    track, s = _dense(STRAIGHT)
    cut = np.array([p + (0, 0.3 if 1.0 < p[0] < 1.5 else 0.0) for p in track])  # drove 0.3 m beside 1-1.5 m
    # Within 5 cm of where it left and came back, the track was followed.
    assert skipped_stretches(track, s, cut, [], 4.0) == [(1.06, 1.44)]
    assert skipped_stretches(track, s, cut, [(0.9, 1.6)], 4.0) == []
    assert progress_s(cut, track, s)[-1] == pytest.approx(4.0)


# End to end, seeded: six of the benchmark's worlds (tools/avoidance_drawn_trials.py), each
# asserted to end without contact: a crossing stroke in the room, a crossing one with three
# obstacles, an open one with the motors 40 % weak, a closed one with them 40 % strong; and two
# room worlds whose detour, as high as the room abeam its obstacle allowed, ran into the wall on the
# outside of a bend (a closed stroke, 33 cm into it, and a crossing one, 3 cm).
END_TO_END = [("room/nominal", 5), ("open/nominal", 17), ("open/weak-40%", 12), ("open/strong+40%", 15),
              ("room/nominal", 57), ("room/nominal", 51)]


@pytest.mark.parametrize("set_name,seed", END_TO_END)
def test_benchmark_worlds_run_end_to_end_without_contact(set_name, seed, robot, tmp_path):
    import sim_device

    sim_device.register()
    cfg = load_controller_config()
    trial_set = next(s for s in drawn_benchmark.SETS if s.name == set_name)
    r = drawn_benchmark.trial(trial_set, seed, tmp_path, robot, cfg, SPEED_M_S, detour_reach_m(cfg))
    assert r["detours"] >= 1, "the world puts an obstacle in the way"
    assert r["collisions"] == 0 and r["clearance_cm"] > 0
