"""The one arrival (host/eval/metrics.py), a run's account (run_report.py), the track check (host/run/track_check.py)."""
import math
from types import SimpleNamespace

import pytest

from host.eval.metrics import arrival_s, track_progress
from host.eval.run_report import detour_spans, run_report
from host.planner.avoidance import AvoidanceEvent
from host.run.track_check import blocked_stretches
from host.world.load import world_from_dict


def figure_eight(n=400):
    """A lemniscate from its crossing (0, 0) round both lobes back to it: it passes its end midway."""
    return [(math.sin(2 * math.pi * i / n), math.sin(4 * math.pi * i / n) / 2) for i in range(n + 1)]


def test_a_self_crossing_track_arrives_at_its_end_not_where_it_passes_it():
    path = figure_eight()
    times = [0.01 * i for i in range(len(path))]
    along, off = track_progress(path, path)
    assert max(off) < 1e-9 and along[-1] == pytest.approx(sum(math.dist(a, b) for a, b in zip(path, path[1:])))
    assert arrival_s(times, path, along, path) == pytest.approx(times[-1] - 0.01 * 2, abs=0.02)


def test_a_run_that_stops_at_the_start_of_a_closed_track_has_not_arrived():
    path = figure_eight()
    still = [path[0]] * 50
    along, _ = track_progress(path, still)
    assert arrival_s([0.01 * i for i in range(50)], still, along, path) is None


def test_an_arrival_is_where_the_run_ends():
    path = [(0.0, 0.0), (1.0, 0.0)]
    positions = [(0.5, 0.0), (0.99, 0.0), (1.05, 0.0), (0.98, 0.0), (0.99, 0.0)]  # in, out by 5 cm, in again
    along, _ = track_progress(path, positions)
    assert arrival_s([0, 1, 2, 3, 4], positions, along, path) == 1  # when it first got there
    assert arrival_s([0, 1, 2], positions[:3], along[:3], path) is None  # it did not stay


def _record(path, xs):
    # The reference's clock runs at 0.8 of the run's (a wheel at its limit): the report speaks the run's.
    rows = [dict(t_s=0.1 * i, ref_t_s=0.08 * i, x_m=x, y_m=y, true_x_m=x, true_y_m=y) for i, (x, y) in enumerate(xs)]
    return SimpleNamespace(rows=rows, path=path, stopped_by="done")


def test_the_account_of_a_detour_its_rejoin_and_the_tracking_outside_it():
    path = [(0.0, 0.0), (2.0, 0.0)]
    # On the track, out to 0.5 m round an obstacle (samples 5-14), back 1 cm off, then at the end.
    xs = [(0.1 * i, 0.0) for i in range(5)] + [(0.5 + 0.1 * i, 0.5) for i in range(10)] + \
         [(1.5 + 0.1 * i, 0.01) for i in range(5)] + [(2.0, 0.0)] * 3
    events = [AvoidanceEvent(0.4, "detour", dict(obstacle=(1.0, 0.0, 0.2), side="left", lateral_offset_m=0.5,
                                                  along_axis_m=0.6)),
              AvoidanceEvent(0.48, "widen", dict(obstacle=(1.0, 0.0, 0.25), side="left", lateral_offset_m=0.55,
                                                 along_axis_m=0.6)),
              AvoidanceEvent(1.2, "rejoined", dict(x_m=1.5, y_m=0.01))]
    planner = SimpleNamespace(events=events, stopped=None)
    emulator = SimpleNamespace(collisions=0, min_clearance_m=0.12)
    report = run_report(_record(path, xs), planner, emulator)
    assert detour_spans(events) == [(0.4, 1.2)]
    (detour,) = report["detours"]
    assert detour["t_s"] == pytest.approx(0.5)
    assert detour["widened"] == 1 and detour["lateral_offset_m"] == 0.55 and detour["side"] == "left"
    assert detour["rejoin"] == dict(t_s=pytest.approx(1.5), error_cm=1.0)
    assert report["followed_within_2cm_fraction"] == 1.0  # the detour's samples do not count
    assert report["arrived"] and report["arrival_s"] == pytest.approx(2.0) and report["end_error_cm"] == 0.0
    assert report["min_clearance_cm"] == 12.0 and report["safe_stop"] is None


def test_a_detour_never_rejoined_spans_to_the_end_and_the_stop_is_reported():
    events = [AvoidanceEvent(0.8, "detour", dict(obstacle=(1.0, 0.0, 0.2), side="right", lateral_offset_m=0.5,
                                                  along_axis_m=0.6)),
              AvoidanceEvent(0.96, "stop", dict(reason="detour blocked", x_m=0.9, y_m=-0.3))]
    planner = SimpleNamespace(events=events, stopped="detour blocked")
    xs = [(0.1 * i, 0.0) for i in range(10)] + [(0.9, -0.3)] * 5
    report = run_report(_record([(0.0, 0.0), (2.0, 0.0)], xs), planner, None)
    assert detour_spans(events) == [(0.8, math.inf)]
    assert report["detours"][0]["rejoin"] is None and not report["arrived"]
    assert report["safe_stop"]["reason"] == "detour blocked" and report["collisions"] is None
    assert report["safe_stop"]["t_s"] == pytest.approx(1.2)
    assert report["source"] == "ground truth" and report["track_followed_m"] == pytest.approx(0.9, abs=0.01)


def test_the_track_check_names_the_obstacle_in_the_way_and_not_the_one_beside():
    world = world_from_dict({"name": "w", "description": "two circles", "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
                             "circle": [{"x_m": 1.0, "y_m": 0.0, "radius_m": 0.15},
                                        {"x_m": 2.0, "y_m": 1.0, "radius_m": 0.15}]})
    (blocked,) = blocked_stretches(world, [(0.0, 0.0), (3.0, 0.0)], robot_radius_m=0.234)
    assert "(1.00, 0.00) m" in blocked.what
    assert blocked.from_m == pytest.approx(1.0 - 0.384, abs=0.011) and blocked.to_m == pytest.approx(1.384, abs=0.011)
