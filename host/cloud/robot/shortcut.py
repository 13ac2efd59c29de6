"""Path shortcutting: the shortest subsequence of a path's waypoints whose straight hops are all clear."""
from __future__ import annotations

import numpy as np

from host.cloud.shared.geometry import ObstacleSet


def path_length_m(waypoints: np.ndarray) -> float:
    return float(np.hypot(*np.diff(waypoints, axis=0).T).sum()) if len(waypoints) > 1 else 0.0


def shortcut(waypoints: np.ndarray, obstacles: ObstacleSet, clearance_m: float) -> np.ndarray:
    """Drop waypoints wherever a straight hop is clear, choosing the shortest result exactly.

    Every pair (i, j) of waypoints is tested in one vectorised call (a path has tens of waypoints,
    so a few hundred segments); a dynamic programme over the "clear hop" DAG then picks the
    shortest subsequence. Hops of the original path stay allowed even if they were checked with a
    smaller radius (a start close to an obstacle), so the result is never worse than the input.
    """
    w = len(waypoints)
    if w <= 2:
        return waypoints
    i_idx, j_idx = np.triu_indices(w, k=2)
    clear = np.zeros((w, w), dtype=bool)
    clear[i_idx, j_idx] = obstacles.segments_clear(waypoints[i_idx], waypoints[j_idx], clearance_m)
    clear[np.arange(w - 1), np.arange(1, w)] = True
    dist = np.hypot(waypoints[:, None, 0] - waypoints[None, :, 0], waypoints[:, None, 1] - waypoints[None, :, 1])
    best = np.full(w, np.inf)
    best[0] = 0.0
    previous = np.zeros(w, dtype=int)
    for j in range(1, w):
        candidates = np.where(clear[:j, j], best[:j] + dist[:j, j], np.inf)
        previous[j] = int(np.argmin(candidates))
        best[j] = candidates[previous[j]]
    keep = [w - 1]
    while keep[-1] != 0:
        keep.append(previous[keep[-1]])
    return waypoints[keep[::-1]]
