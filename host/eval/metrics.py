"""Tracking metrics of a run against its reference path, from the emulator's ground truth."""
from __future__ import annotations

import math

import numpy as np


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


def summarize(record, reference_duration_s: float, arrive_within_m: float = 0.03) -> dict:
    rows = record.rows
    truth = [(r["true_x_m"], r["true_y_m"]) for r in rows] if rows and "true_x_m" in rows[0] else \
            [(r["x_m"], r["y_m"]) for r in rows]
    xt = cross_track_m(record.path, truth)
    end = record.path[-1]
    arrival = None
    for r, pos in zip(rows, truth):
        if r["t_s"] >= reference_duration_s and math.dist(pos, end) <= arrive_within_m:
            arrival = r["t_s"]
            break
    steps = sorted(record.step_us)
    return dict(
        rms_xtrack_cm=100 * float(np.sqrt(np.mean(xt ** 2))), max_xtrack_cm=100 * float(xt.max()),
        final_error_cm=100 * math.dist(truth[-1], end), arrival_s=arrival,
        time_s=arrival if arrival is not None else record.duration_s,
        effort=float(np.mean([r["effort"] for r in rows])), saturated=sum(bool(r["saturated"]) for r in rows),
        samples=len(rows), step_us_median=steps[len(steps) // 2] if steps else None,
    )
