"""The speed profile along a path against plain sequential passes, and the limits it keeps."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from host.planner.trajectory import TrajectoryError, from_path


def sequential_profile(points, v_max, a_max, stop_at_end, start_speed):
    """The forward and backward passes point by point, over the curvature-limited speed."""
    s = [0.0]
    for a, b in zip(points, points[1:]):
        s.append(s[-1] + math.dist(a, b))
    limit = [v_max]
    for a, b, c in zip(points, points[1:], points[2:]):
        area2 = abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        d = math.dist(a, b) * math.dist(b, c) * math.dist(a, c)
        k = 2.0 * area2 / d if d > 0 else 0.0
        limit.append(min(v_max, math.sqrt(a_max / k)) if k > 1e-9 else v_max)
    limit.append(v_max)
    limit[0] = min(limit[0], max(0.0, start_speed))
    if stop_at_end:
        limit[-1] = 0.0
    v = limit[:]
    for i in range(1, len(v)):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * a_max * (s[i] - s[i - 1])))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * a_max * (s[i + 1] - s[i])))
    return s, v


steps = st.tuples(st.floats(0.005, 0.2), st.floats(-math.pi, math.pi))


@settings(max_examples=200, deadline=None)
@given(st.lists(steps, min_size=1, max_size=150), st.floats(0.1, 1.0), st.floats(0.2, 3.0), st.booleans(),
       st.floats(0.0, 1.0))
def test_the_profile_is_the_fastest_within_its_limits(walk, v_max, a_max, stop_at_end, start_speed):
    points = [(0.0, 0.0)]
    for hop, angle in walk:
        points.append((points[-1][0] + hop * math.cos(angle), points[-1][1] + hop * math.sin(angle)))
    trajectory = from_path("walk", points, v_max, a_max, stop_at_end=stop_at_end, start_speed_m_s=start_speed)
    s, v = sequential_profile(points, v_max, a_max, stop_at_end, start_speed)
    assert trajectory.s == pytest.approx(s, abs=1e-9)
    assert trajectory.v == pytest.approx(v, abs=1e-9)
    assert all(x <= v_max + 1e-12 for x in trajectory.v)
    for i in range(1, len(s)):
        assert abs(trajectory.v[i] ** 2 - trajectory.v[i - 1] ** 2) <= 2 * a_max * (s[i] - s[i - 1]) + 1e-9
    assert all(b >= a for a, b in zip(trajectory.t, trajectory.t[1:]))


def test_repeated_points_are_dropped_and_too_few_are_refused():
    trajectory = from_path("dup", [(0.0, 0.0), (0.0, 0.0), (0.5, 0.0), (0.5, 0.0), (1.0, 0.0)], 0.5, 1.0)
    assert trajectory.xy == [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)]
    with pytest.raises(TrajectoryError, match="at least two distinct points"):
        from_path("one", [(1.0, 2.0), (1.0, 2.0)], 0.5, 1.0)
    with pytest.raises(TrajectoryError, match="at least two distinct points"):
        from_path("none", [], 0.5, 1.0)
