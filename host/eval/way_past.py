"""Whether a way past exists: a collision-free path for the robot's grown disc along a track, within a detour's reach of it.

The search runs in the track's own frame, a grid over arc length s and signed offset n (the
point p(s) + n N(s)): a cell is free when the disc there clears every obstacle and wall, and a
way exists when the free cells connect (s = 0, n = 0) to (s = end, n = 0) (scipy.ndimage.label).
Searching in (s, n) rather than over the floor keeps a closed or self-crossing track from being
"passed" by a shortcut between its branches, as the planner's detours in the track's frame
cannot take one either; the map from (s, n) to the floor is continuous, so a connected run of
free cells is a path the disc can drive. The corridor goes on straight past the track's ends by the
reach: an omnidirectional robot may step back at the start and come at its goal from beyond it. No geometry library fits this frame (shapely is not in
the environment, and its buffers would allow the shortcuts), so the grid is built here with numpy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

GROWTH_M = 0.05  # issue 19: the robot's disc grown by 5 cm
# The corridor a detour may use, each side of the track: the planner's avoidance.max_offset_m
# (0.8 m today) widened by the largest obstacle radius of the benchmark's worlds (0.4 m), the
# room the issue asks the detour's width to find when the sonars and the map show it free.
EXTRA_REACH_M = 0.40
STEP_S_M = 0.02
STEP_N_M = 0.01


def detour_reach_m(cfg) -> float:
    """The corridor's half-width: the planner's configured offset cap and EXTRA_REACH_M."""
    return cfg["avoidance.max_offset_m"] + EXTRA_REACH_M


@dataclass(frozen=True)
class WayPast:
    exists: bool
    reason: str  # why not (empty when a way exists)
    blocked_at_s_m: float | None = None  # the arc length no way gets beyond


def _segment_distance(px, py, seg) -> np.ndarray:
    x1, y1, x2, y2 = seg
    dx, dy = x2 - x1, y2 - y1
    f = np.clip(((px - x1) * dx + (py - y1) * dy) / max(dx * dx + dy * dy, 1e-18), 0.0, 1.0)
    return np.hypot(px - x1 - f * dx, py - y1 - f * dy)


def _frame(track: np.ndarray, step_m: float, beyond_m: float):
    """The track resampled every step_m and carried on straight for beyond_m before its start and
    after its end (the robot may come at its goal from past it, or step back at the start): its
    points, unit normals (left), arc lengths (negative before the start) and the indices of the
    start and the end."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(track, axis=0).T))])
    grid = np.append(np.arange(0.0, s[-1], step_m), s[-1])
    pts = np.stack([np.interp(grid, s, track[:, 0]), np.interp(grid, s, track[:, 1])], axis=1)
    d = np.gradient(pts, axis=0)
    d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    k = np.arange(1, int(round(beyond_m / step_m)) + 1) * step_m
    before, after = pts[0] - k[::-1, None] * d[0], pts[-1] + k[:, None] * d[-1]
    d = np.vstack([np.repeat(d[:1], len(k), axis=0), d, np.repeat(d[-1:], len(k), axis=0)])
    grid = np.concatenate([-k[::-1], grid, grid[-1] + k])
    return np.vstack([before, pts, after]), np.stack([-d[:, 1], d[:, 0]], axis=1), grid, len(k), len(k) + len(pts) - 1


def _describe(blockers: list[str]) -> str:
    if not blockers:
        return "the corridor's edge"
    return blockers[0] if len(blockers) == 1 else ", ".join(blockers[:-1]) + " and " + blockers[-1]


def way_past(track, circles, disc_radius_m: float, reach_m: float, walls=(), bounds=None) -> WayPast:
    """track: the drawn track's points (m); circles: (x, y, radius); walls: segments (x1, y1, x2, y2);
    bounds: (x_min, x_max, y_min, y_max) of a walled room (outside it is solid), or None."""
    pts, normals, s, first, last = _frame(np.asarray(track, dtype=float), STEP_S_M, reach_m)
    n = np.arange(-round(reach_m / STEP_N_M), round(reach_m / STEP_N_M) + 1) * STEP_N_M
    centre = len(n) // 2
    px = pts[:, 0, None] + n[None, :] * normals[:, 0, None]
    py = pts[:, 1, None] + n[None, :] * normals[:, 1, None]
    blocked_by = {}
    for k, (cx, cy, r) in enumerate(circles):
        blocked_by[f"obstacle {k + 1} (r {r:.2f} m)"] = np.hypot(px - cx, py - cy) < r + disc_radius_m
    wall_hit = np.zeros(px.shape, dtype=bool)
    for seg in walls:
        wall_hit |= _segment_distance(px, py, seg) < disc_radius_m
    if bounds is not None:
        x0, x1, y0, y1 = bounds
        wall_hit |= (px < x0 + disc_radius_m) | (px > x1 - disc_radius_m) | (py < y0 + disc_radius_m) | (py > y1 - disc_radius_m)
    if wall_hit.any():
        blocked_by["the wall"] = wall_hit
    blocked = np.zeros(px.shape, dtype=bool)
    for hit in blocked_by.values():
        blocked |= hit

    def at(i: int) -> list[str]:
        return [name for name, hit in blocked_by.items() if hit[i, centre]]

    if blocked[first, centre]:
        return WayPast(False, f"the disc at the start touches {_describe(at(first))}", 0.0)
    if blocked[last, centre]:
        return WayPast(False, f"the disc at the track's end touches {_describe(at(last))}", float(s[last]))
    labels, _ = ndimage.label(~blocked)
    mine = labels == labels[first, centre]
    if mine[last, centre]:
        return WayPast(True, "")
    reached = int(np.nonzero(mine.any(axis=1))[0].max())
    if reached >= last:
        names = [name for name, hit in blocked_by.items() if hit[last - 10:].any()]
        return WayPast(False, f"the track's end is shut in by {_describe(names)} for the {2 * disc_radius_m:.2f} m disc",
                       float(s[last]))
    front = reached + 1
    names = [name for name, hit in blocked_by.items() if hit[front].any()]
    return WayPast(False, f"no gap for the {2 * disc_radius_m:.2f} m disc within {reach_m:.2f} m of the track at "
                          f"s = {s[front]:.2f} m: {_describe(names)}", float(s[front]))
