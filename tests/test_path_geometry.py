"""The path index against a plain scalar reference; the sweep at rest; the detour's shape cache."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.planner.detour import detour_offsets
from host.planner.path_geometry import PathIndex
from host.planner.sweep import StationarySweep


def scalar_locate(points, p):
    """The nearest point of the polyline by brute force: (arc length, signed lateral offset)."""
    best, s0 = (math.inf, 0.0, 0.0), 0.0
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        dx, dy = x1 - x0, y1 - y0
        seg2 = dx * dx + dy * dy
        seg = math.sqrt(seg2)
        f = 0.0 if seg2 == 0 else max(0.0, min(1.0, ((p[0] - x0) * dx + (p[1] - y0) * dy) / seg2))
        d = math.hypot(p[0] - x0 - f * dx, p[1] - y0 - f * dy)
        if d < best[0]:
            side = (dx * (p[1] - y0) - dy * (p[0] - x0)) / (seg or 1.0)
            best = (d, s0 + f * seg, math.copysign(d, side) if side else 0.0)
        s0 += seg
    return best[1], best[2]


def scalar_distance(points, p):
    """The point's distance from the polyline by brute force."""
    best = math.inf
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        dx, dy = x1 - x0, y1 - y0
        seg2 = dx * dx + dy * dy
        f = 0.0 if seg2 == 0 else max(0.0, min(1.0, ((p[0] - x0) * dx + (p[1] - y0) * dy) / seg2))
        best = min(best, math.hypot(p[0] - x0 - f * dx, p[1] - y0 - f * dy))
    return best


coords = st.floats(-5, 5, allow_nan=False)
polylines = st.lists(st.tuples(coords, coords), min_size=2, max_size=40).filter(
    lambda pts: sum(math.dist(a, b) for a, b in zip(pts, pts[1:])) > 1e-3)


@settings(max_examples=200, deadline=None)
@given(polylines, st.tuples(coords, coords))
def test_locate_finds_the_nearest_point_as_a_scalar_search_does(points, p):
    index = PathIndex(points)
    s, lateral = index.locate(p)
    s_ref, lateral_ref = scalar_locate(index.points, p)
    # Ties between equally near segments may pick either; the distance is the same.
    assert abs(lateral) == pytest.approx(abs(lateral_ref), abs=1e-9)
    if lateral:  # (a point on a segment's line beyond its end has no side: offset 0, as in the reference)
        x, y = index.point_at(s, 0.0)
        assert math.hypot(p[0] - x, p[1] - y) == pytest.approx(abs(lateral), abs=1e-6)


@settings(max_examples=100, deadline=None)
@given(polylines, st.lists(st.tuples(st.floats(-1, 60), st.floats(-2, 2)), min_size=1, max_size=20))
def test_points_at_is_point_at_for_many(points, samples):
    index = PathIndex(points)
    many = index.points_at([s for s, _ in samples], [n for _, n in samples])
    for (s, n), (x, y) in zip(samples, many):
        px, py = index.point_at(s, n)
        assert (x, y) == (pytest.approx(px, abs=1e-9), pytest.approx(py, abs=1e-9))


@settings(max_examples=200, deadline=None)
@given(polylines, st.lists(st.tuples(coords, coords), min_size=1, max_size=20))
def test_distances_are_each_points_distance_from_the_path(points, queries):
    index = PathIndex(points)
    assert index.distances(queries).tolist() == pytest.approx([scalar_distance(index.points, q) for q in queries], abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(polylines, st.lists(st.tuples(coords, coords), min_size=1, max_size=10))
def test_a_remembered_whole_path_answer_is_the_answer(points, queries):
    index = PathIndex(points)
    first = [index.locate(q) for q in queries]
    index.locate(queries[0], window=3)  # a windowed search in between moves only its own hint
    assert [index.locate(q) for q in queries] == first
    assert first == [PathIndex(points).locate(q) for q in queries]


def test_the_sweep_at_rest_steps_out_dwells_and_comes_back():
    step, dwell, rate = math.radians(15), 0.18, 1.5
    sweep = StationarySweep((1.0, 2.0), 0.3, step, 3, dwell, rate, settle_s=0.5)
    assert sweep.duration_s == pytest.approx(0.5 + 6 * step / rate + 3 * dwell)
    assert sweep.offset(0.4) == (0.0, 0.0)  # still settling
    seen = {round(math.degrees(sweep.offset(t / 100)[0])) for t in range(0, 250)}
    assert {15, 30, 45} <= seen and max(seen) == 45
    ref = sweep(sweep.duration_s + 1.0)
    assert (ref.x_m, ref.y_m, ref.heading_rad) == (1.0, 2.0, 0.3)  # back where it started, standing
    for t in (0.6, 1.0, 1.5, 2.0):
        r = sweep(t)
        assert (r.x_m, r.y_m, r.vx_m_s, r.vy_m_s) == (1.0, 2.0, 0.0, 0.0)  # it turns in place


def test_the_detour_shape_is_the_same_from_the_cache():
    first = detour_offsets(0.3, 1.9, 1.2, 0.55)
    again = detour_offsets(0.3, 1.9, 1.2, 0.55)
    assert first == again
    s_obs_n = min(first, key=lambda p: abs(p[0] - 1.2))[1]
    assert s_obs_n == pytest.approx(0.55, abs=0.02)
