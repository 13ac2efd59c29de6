"""An obstacle's circle fitted to its echoes' ranges: each echo is the nearest point of the disc inside the sensor's cone.

Written by hand rather than with scipy.optimize.least_squares: three unknowns over at most a few
dozen echoes, fitted at each new echo inside the planner's cycle, where least_squares' setup alone
costs about a millisecond; a few damped Gauss-Newton steps in numpy cost some tens of microseconds.
"""
from __future__ import annotations

import math

import numpy as np

# A sonar hears a surface met within this angle of its normal (the emulator's specular limit,
# sim_device/sonar_model.py); an edge ray grazing the disc further out hears nothing.
MAX_INCIDENCE_SIN = math.sin(math.radians(60.0))
# The range's spread (sim_device/sonar_model.py's assumption: 0.5 cm + 0.5 % of the range).
RANGE_SIGMA_FLOOR_M, RANGE_SIGMA_FRACTION = 0.005, 0.005
FIT_MIN_ECHOES = 5     # fewer than this, and the size stays the assumed one
FIT_MAX_ECHOES = 40    # the latest ones: the nearest, best placed
FIT_MAX_CHI = 3.0      # the weighted residuals' RMS beyond which the echoes are not of one disc
FIT_MAX_SIGMA_R_M = 0.04  # a radius the echoes leave looser than this is not taken
FIT_STEPS = 8
SETTLED_STEP_M = 1e-4  # a step this small: the fit has settled
START_RADII_M = (0.06, 0.15, 0.3, 0.45)  # the benchmark's and the sizes: 0.05-0.40 m
JACOBIAN_STEP_M = 1e-5
JACOBIAN_STEPS = np.eye(3) * JACOBIAN_STEP_M
LEAST_RADIUS_M = 0.02  # a disc is not taken for a point


def model_range(c, radius, origins, axes, cone_half_rad):
    """The range each sensor would read from a disc (c, radius): the nearest point of the disc
    inside the cone; and by how far the cone's nearest edge ray misses it (0 where it hits).
    c (..., 2) and radius (...) may hold several discs: the results are (..., echoes)."""
    c, radius = np.asarray(c, dtype=float), np.asarray(radius, dtype=float)[..., None]
    wx = c[..., 0, None] - origins[:, 0]
    wy = c[..., 1, None] - origins[:, 1]
    dist = np.hypot(wx, wy)
    cos_off = np.clip((wx * axes[:, 0] + wy * axes[:, 1]) / np.maximum(dist, 1e-9), -1.0, 1.0)
    theta = np.maximum(np.arccos(cos_off) - cone_half_rad, 0.0)
    aside = dist * np.sin(theta)
    reach = radius * np.where(theta > 0.0, MAX_INCIDENCE_SIN, 1.0)
    miss = np.maximum(aside - reach, 0.0)
    rng = dist * np.cos(theta) - np.sqrt(np.maximum(radius * radius - aside * aside, 0.0))
    return rng, miss


def fit_circle(points, origins, start, cone_half_rad, fresh: bool = True):
    """((x, y, radius, radius's standard deviation, the centre's) fitted to the echoes, or None when they are too
    few, not of one disc, or leave the radius loose; the best (x, y, radius) found, to begin the next
    fit from). start: (x, y, radius) to begin from; fresh:
    also from discs of a few sizes (no fit before to begin from)."""
    if len(points) < FIT_MIN_ECHOES:
        return None, None
    p = np.asarray(points[-FIT_MAX_ECHOES:], dtype=float)
    o = np.asarray(origins[-FIT_MAX_ECHOES:], dtype=float)
    v = p - o
    ranges = np.hypot(v[:, 0], v[:, 1])
    axes = v / np.maximum(ranges, 1e-9)[:, None]
    sigma = RANGE_SIGMA_FLOOR_M + RANGE_SIGMA_FRACTION * ranges

    def residuals(q):
        """Weighted residuals of the disc q (x, y, radius), or of several, q (k, 3) -> (k, 2 n)."""
        rng, miss = model_range(q[..., :2], q[..., 2], o, axes, cone_half_rad)
        return np.concatenate(((rng - ranges) / sigma, miss / sigma), axis=-1)

    # The range along the line of sight and the radius trade off (a nearer, smaller disc echoes
    # alike head-on): besides the start, discs of a few sizes behind the nearest echo are tried.
    near = int(np.argmin(ranges))
    starts = [np.asarray(start, dtype=float)]
    if fresh:
        starts += [np.array([*(p[near] + axes[near] * r0), r0]) for r0 in START_RADII_M]
    # Every start descends at once (one evaluation for all): the best is kept.
    qs, rs, costs = _descend(residuals, np.array(starts))
    best = int(np.argmin(np.where(np.isfinite(costs), costs, np.inf)))
    q, r, cost = qs[best], rs[best], float(costs[best])
    chi = math.sqrt(cost / len(ranges))
    if not np.all(np.isfinite(q)):
        return None, start
    if chi > FIT_MAX_CHI:
        return None, tuple(q)
    jac = _jacobian(residuals, q, r)
    try:
        cov = np.linalg.inv(jac.T @ jac) * max(chi * chi, 1.0)
    except np.linalg.LinAlgError:
        return None, tuple(q)
    sigma_r = math.sqrt(max(cov[2, 2], 0.0))
    if not sigma_r <= FIT_MAX_SIGMA_R_M:
        return None, tuple(q)
    sigma_xy = math.sqrt(max(cov[0, 0] + cov[1, 1], 0.0))
    return (float(q[0]), float(q[1]), float(q[2]), sigma_r, sigma_xy), tuple(q)


def _descend(residuals, q):
    """Damped Gauss-Newton (Levenberg-Marquardt) steps from each disc of q (k, 3), side by side:
    (q, residuals, cost) for each."""
    q = q.copy()
    damping = np.full(len(q), 1e-3)
    r = residuals(q)
    cost = np.einsum("km,km->k", r, r)
    settled = np.zeros(len(q), dtype=bool)
    for _ in range(FIT_STEPS):
        jac = _jacobian(residuals, q, r)                      # (k, m, 3)
        jtj = np.einsum("kmi,kmj->kij", jac, jac)
        grad = np.einsum("kmi,km->ki", jac, r)
        diag = np.einsum("kii->ki", jtj)
        lhs = jtj + (damping[:, None] * (diag + 1e-9))[:, :, None] * np.eye(3)
        step = np.linalg.solve(lhs, -grad[:, :, None])[:, :, 0]
        trial = q + step
        trial[:, 2] = np.maximum(trial[:, 2], LEAST_RADIUS_M)
        r_trial = residuals(trial)
        cost_trial = np.einsum("km,km->k", r_trial, r_trial)
        better = cost_trial < cost
        q[better], r[better], cost[better] = trial[better], r_trial[better], cost_trial[better]
        damping = np.where(better, damping * 0.3, damping * 10.0)
        settled |= np.max(np.abs(step), axis=1) < SETTLED_STEP_M
        if settled.all():
            break
    return q, r, cost


def _jacobian(residuals, q, r):
    """Forward differences, the three shifted discs of each in one evaluation: (..., m, 3)."""
    shifted = residuals(q[..., None, :] + JACOBIAN_STEPS)     # (..., 3, m)
    return np.swapaxes((shifted - r[..., None, :]) / JACOBIAN_STEP_M, -1, -2)
