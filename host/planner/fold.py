"""A detour's path beyond the fold of a sharp curve: the steps that turn back left out, and how near it comes to a point."""
from __future__ import annotations

import math

import numpy as np


TURN_BACK_COS = math.cos(math.radians(100))  # a step turning back by more than this from the last runs backwards


def unfolded(points) -> np.ndarray:
    """The indices of the points kept when every step that turns back on the path so far is left out."""
    xy = np.asarray(points, dtype=float)
    d = np.diff(xy, axis=0)
    a, b = d[:-1], d[1:]
    if not np.any((a * b).sum(axis=1) < TURN_BACK_COS * np.hypot(a[:, 0], a[:, 1]) * np.hypot(b[:, 0], b[:, 1])):
        return np.arange(len(xy))  # no step turns back (the common case: answered without the loop)
    # Plain floats: the loop runs within a control cycle, and numpy's scalars cost more than the work.
    pts = [(float(x), float(y)) for x, y in points]
    kept = [0]
    lx = ly = 0.0  # the last kept step
    for k in range(1, len(pts)):
        px, py = pts[kept[-1]]
        sx, sy = pts[k][0] - px, pts[k][1] - py
        length = math.hypot(sx, sy)
        if length < 1e-6:
            continue
        if len(kept) >= 2 and sx * lx + sy * ly < TURN_BACK_COS * length * math.hypot(lx, ly):
            continue
        kept.append(k)
        lx, ly = sx, sy
    if kept[-1] != len(xy) - 1:
        kept.append(len(xy) - 1)  # the rejoin stays
    return np.array(kept)


def closest(points, centre) -> float:
    """The least distance from the polyline to a point."""
    xy = np.asarray(points, dtype=float)
    a, d = xy[:-1], np.diff(xy, axis=0)
    w = np.asarray(centre, dtype=float) - a
    f = np.clip((w * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-12), 0.0, 1.0)
    return float(np.min(np.hypot(w[:, 0] - f * d[:, 0], w[:, 1] - f * d[:, 1])))
