"""Tracking metrics of a run against its track, and the one definition of an arrival: the true position at the end."""
from __future__ import annotations

import bisect
import math

import numpy as np

# An arrival: the robot's true position (ground truth on the emulator; the estimate on hardware)
# this near the track's end, having followed the track that far, and there still when the run
# ends; its time is when it first got there. The paper's run is judged so.
ARRIVE_WITHIN_M = 0.03
# Progress along the track is the nearest point within this stretch of track around the last
# one (back, ahead): never the other branch where a closed or self-crossing track passes near itself.
PROGRESS_WINDOW_M = (0.05, 0.30)


def cross_track_m(path_xy, positions_xy) -> np.ndarray:
    """Distance from each position to the nearest point of the polyline path (vectorised)."""
    p = np.asarray(path_xy, dtype=float)
    q = np.asarray(positions_xy, dtype=float)
    a, b = p[:-1], p[1:]
    d = b - a
    seg2 = np.maximum((d * d).sum(axis=1), 1e-18)
    rel = q[:, None, :] - a[None, :, :]
    f = np.clip((rel * d[None]).sum(axis=2) / seg2[None], 0.0, 1.0)
    closest = a[None] + f[..., None] * d[None]
    return np.sqrt(((q[:, None, :] - closest) ** 2).sum(axis=2)).min(axis=1)


def true_positions(rows) -> tuple[list[tuple[float, float]], str]:
    """Where the robot truly was at each sample, and whence: the emulator's ground truth, or on
    hardware the pose estimate (localized against a room, or odometry), which is all there is."""
    if rows and "true_x_m" in rows[0]:
        return [(r["true_x_m"], r["true_y_m"]) for r in rows], "ground truth"
    source = "localized" if rows and "odometry_x_m" in rows[0] else "odometry"
    return [(r["x_m"], r["y_m"]) for r in rows], source


def track_progress(path_xy, positions_xy) -> tuple[list[float], list[float]]:
    """(arc length along the track, distance from it) of each position, followed sample by sample
    from the track's start (PROGRESS_WINDOW_M), as the robot goes along it."""
    path = [tuple(p) for p in path_xy]
    arc = [0.0]
    for a, b in zip(path, path[1:]):
        arc.append(arc[-1] + math.dist(a, b))
    back, ahead = PROGRESS_WINDOW_M
    s_now, along, off = 0.0, [], []
    for qx, qy in positions_xy:
        first = max(bisect.bisect_right(arc, s_now - back) - 1, 0)
        last = min(bisect.bisect_left(arc, s_now + ahead), len(path) - 1)
        best = (math.inf, s_now)
        for i in range(first, max(last, first + 1)):
            (ax, ay), (bx, by) = path[i], path[min(i + 1, len(path) - 1)]
            dx, dy = bx - ax, by - ay
            seg2 = dx * dx + dy * dy
            f = min(max(((qx - ax) * dx + (qy - ay) * dy) / seg2, 0.0), 1.0) if seg2 > 0 else 0.0
            d = math.hypot(qx - ax - f * dx, qy - ay - f * dy)
            if d < best[0]:
                best = (d, arc[i] + f * math.sqrt(seg2))
        off.append(best[0])
        s_now = best[1]
        along.append(s_now)
    return along, off


def arrival_s(times_s, positions_xy, along_m, path_xy, not_before_s: float = -math.inf) -> float | None:
    """When the robot arrived: the first sample (from not_before_s on) within ARRIVE_WITHIN_M of
    the track's end, having followed the track to it; None unless the run also ends there (a
    robot that reaches the end and drifts away from it has not arrived)."""
    end = path_xy[-1]
    length = sum(math.dist(a, b) for a, b in zip(path_xy, path_xy[1:]))

    def there(pos, s) -> bool:
        return s >= length - 2 * ARRIVE_WITHIN_M and math.dist(pos, end) <= ARRIVE_WITHIN_M

    if not positions_xy or not there(positions_xy[-1], along_m[-1]):
        return None
    return next((t for t, pos, s in zip(times_s, positions_xy, along_m) if t >= not_before_s and there(pos, s)), None)


def summarize(record, reference_duration_s: float) -> dict:
    """The controller comparison's figures (kiwi eval): the arrival counted once the reference has ended."""
    rows = record.rows
    truth, _ = true_positions(rows)
    xt = cross_track_m(record.path, truth)
    along, _ = track_progress(record.path, truth)
    arrival = arrival_s([r["t_s"] for r in rows], truth, along, record.path, not_before_s=reference_duration_s)
    steps = sorted(record.step_us)
    return dict(
        rms_xtrack_cm=100 * float(np.sqrt(np.mean(xt ** 2))), max_xtrack_cm=100 * float(xt.max()),
        final_error_cm=100 * math.dist(truth[-1], record.path[-1]), arrival_s=arrival,
        time_s=arrival if arrival is not None else record.duration_s,
        effort=float(np.mean([r["effort"] for r in rows])), saturated=sum(bool(r["saturated"]) for r in rows),
        samples=len(rows), step_us_median=steps[len(steps) // 2] if steps else None,
    )
