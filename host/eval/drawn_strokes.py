"""Random strokes as a person draws them: smooth curves of 3-8 m, open, closed or crossing themselves, as a drawn CSV.

The curve itself bends no tighter than the robot can follow at the benchmark's speed without
slowing: curvature <= a / v^2, with a the acceleration drawn trajectories take (half the robot's
limit, host/planner/references.py) and v the cruise speed. The finger adds jitter; the file goes
through host/planner/drawn.py as a user's file does (resampled, smoothed, time-parameterised).
"""
from __future__ import annotations

import math
import pathlib

import numpy as np

from host.planner.references import run_accel_m_s2

LENGTH_RANGE_M = (3.0, 8.0)  # issue 19: strokes of 3-8 m
KINDS = ("open", "closed", "crossing")
KIND_WEIGHTS = (0.5, 0.25, 0.25)
CURVE_STEP_M = 0.01  # the smooth curve's resolution before it is "drawn"
DRAWN_SPACING_M = (0.03, 0.07)  # between a finger's samples every 50 ms (hand_drawn.csv: about 5 cm)
DRAW_PERIOD_MS = 50
JITTER_M = 0.002  # the finger's wobble about the curve it means (1 sigma)
SCALE_M_PER_PX = 0.01  # as scenarios/trajectories/hand_drawn.csv
CLOSED_GAP_M = (0.10, 0.30)  # a drawn loop ends this near its start, not on it
CURVATURE_USE = 0.9  # of the limit, so the finger's jitter stays within it after smoothing


def max_curvature_per_m(robot, speed_m_s: float) -> float:
    """The tightest bend the robot follows at speed_m_s within a drawn trajectory's acceleration."""
    return run_accel_m_s2(robot) / speed_m_s ** 2


def _bend_profile(rng: np.random.Generator, n: int, kappa_max: float, bias: float) -> np.ndarray:
    """A smooth random curvature along n steps: three sines of 0.8-4 m wavelength and a bias, clipped."""
    s = np.arange(n) * CURVE_STEP_M
    g = np.full(n, bias)
    for _ in range(3):
        g += rng.uniform(0.2, 0.6) * np.sin(2 * math.pi * s / rng.uniform(0.8, 4.0) + rng.uniform(0, 2 * math.pi))
    return CURVATURE_USE * kappa_max * np.clip(g, -1.0, 1.0)


def _integrate(kappa: np.ndarray, heading_rad: float) -> np.ndarray:
    theta = heading_rad + np.concatenate([[0.0], np.cumsum(kappa[:-1]) * CURVE_STEP_M])
    steps = np.stack([np.cos(theta), np.sin(theta)], axis=1) * CURVE_STEP_M
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


def _loop(rng: np.random.Generator, kappa_max: float) -> np.ndarray | None:
    """A wobbly ellipse drawn once round from a random point, ending a little short of it; None if it bends too tight."""
    b = rng.uniform(0.6, 1.1)
    a = rng.uniform(b, 2.6)
    phase = rng.uniform(0, 2 * math.pi)
    wobble = [(k, rng.uniform(-0.06, 0.06), rng.uniform(0, 2 * math.pi)) for k in (2, 3)]
    t = np.linspace(0, 2 * math.pi, 2000) + phase
    r = 1 + sum(amp * np.cos(k * t + ph) for k, amp, ph in wobble)
    xy = np.stack([a * r * np.cos(t), b * r * np.sin(t)], axis=1) * (1 if rng.random() < 0.5 else [1, -1])
    perimeter = float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    if not LENGTH_RANGE_M[0] + 0.3 <= perimeter <= LENGTH_RANGE_M[1]:
        return None
    xy = _by_arc_length(xy, perimeter - rng.uniform(*CLOSED_GAP_M))
    return xy if curvature_per_m(xy, 0.10).max() <= CURVATURE_USE * kappa_max else None


def _by_arc_length(xy: np.ndarray, length_m: float) -> np.ndarray:
    """The polyline from its start to length_m along it, every CURVE_STEP_M."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    grid = np.arange(0.0, min(length_m, s[-1]), CURVE_STEP_M)
    return np.stack([np.interp(grid, s, xy[:, 0]), np.interp(grid, s, xy[:, 1])], axis=1)


def curvature_per_m(xy, base_m: float) -> np.ndarray:
    """Menger curvature of points base_m apart along a polyline of roughly even spacing."""
    xy = np.asarray(xy, dtype=float)
    step = float(np.median(np.hypot(*np.diff(xy, axis=0).T)))
    k = max(1, round(base_m / step))
    a, b, c = xy[:-2 * k], xy[k:-k], xy[2 * k:]
    area2 = np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    d = np.hypot(*(b - a).T) * np.hypot(*(c - b).T) * np.hypot(*(c - a).T)
    return np.where(d > 0, 2 * area2 / np.maximum(d, 1e-300), 0.0)


def crosses_itself(xy, step_m: float = 0.05) -> bool:
    """Whether the polyline (thinned to about step_m) crosses itself."""
    from host.world.geometry import segments_touch

    xy = np.asarray(xy, dtype=float)
    thin = [tuple(p) for p in xy[:: max(1, round(step_m / CURVE_STEP_M))]]
    edges = list(zip(thin, thin[1:]))
    return any(segments_touch(*edges[i], *edges[j]) for i in range(len(edges)) for j in range(i + 2, len(edges)))


def smooth_curve(rng: np.random.Generator, kind: str, kappa_max: float) -> np.ndarray:
    """The curve a person means to draw, from (0, 0), every CURVE_STEP_M (tries until one fits its kind)."""
    while True:
        length = rng.uniform(LENGTH_RANGE_M[0] + 0.1, LENGTH_RANGE_M[1] - 0.1)
        if kind == "closed":
            xy = _loop(rng, kappa_max)
            if xy is None:
                continue
            return xy - xy[0]
        bias = rng.uniform(0.5, 0.9) * rng.choice([-1, 1]) if kind == "crossing" else rng.uniform(-0.2, 0.2)
        xy = _integrate(_bend_profile(rng, int(length / CURVE_STEP_M), kappa_max, bias), rng.uniform(0, 2 * math.pi))
        if crosses_itself(xy) == (kind == "crossing"):
            return xy


def write_drawn_csv(path: pathlib.Path, rng: np.random.Generator, curve: np.ndarray) -> pathlib.Path:
    """The curve as a finger draws it on a screen: samples every 50 ms, jitter, pixels with y down."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(curve, axis=0).T))])
    marks = [0.0]
    while marks[-1] < s[-1]:
        marks.append(min(s[-1], marks[-1] + rng.uniform(*DRAWN_SPACING_M)))
    marks = np.array(marks)
    pts = np.stack([np.interp(marks, s, curve[:, 0]), np.interp(marks, s, curve[:, 1])], axis=1)
    pts[1:] += rng.normal(0.0, JITTER_M, size=(len(pts) - 1, 2))  # the stroke starts where the finger lands
    origin_px = np.array([rng.uniform(50, 600), rng.uniform(250, 450)])
    lines = ["# A stroke drawn for the seeded benchmark (host/eval/drawn_strokes.py): screen pixels every 50 ms.",
             f"# scale_m_per_px = {SCALE_M_PER_PX}", "x_px,y_px,t_ms"]
    for i, (x, y) in enumerate(pts):
        lines.append(f"{origin_px[0] + x / SCALE_M_PER_PX:.1f},{origin_px[1] - y / SCALE_M_PER_PX:.1f},{DRAW_PERIOD_MS * i}")
    path.write_text("\n".join(lines) + "\n")
    return path
