"""The Takagi-Sugeno model of a wheel drive: memberships, rules, local models, blending (10)-(12).

Premise variable theta = v / v_max, the wheel's speed as a fraction of its no-load speed. A
geared DC motor behind a servo-pulse driver is not linear over its range (back-EMF, driver and
friction nonlinearity, the dead zone near 127), so the local models (a_i, b_i) of rules centred
at fast reverse, slow and fast forward blend into one model fit for the operating point. The
rules share the nominal values at start; adaptation moves each where it is active.
"""
from __future__ import annotations

from dataclasses import dataclass


def memberships(theta: float, centers: tuple[float, ...]) -> list[float]:
    """Normalised firing strengths h_i(theta): triangles between neighbouring centres with
    shoulders beyond the outer ones, so sum(h) = 1 everywhere (the h_i of (10))."""
    n = len(centers)
    h = [0.0] * n
    if theta <= centers[0]:
        h[0] = 1.0
        return h
    if theta >= centers[-1]:
        h[-1] = 1.0
        return h
    for i in range(n - 1):
        lo, hi = centers[i], centers[i + 1]
        if lo <= theta <= hi:
            w = (theta - lo) / (hi - lo)
            h[i], h[i + 1] = 1.0 - w, w
            return h
    return h


@dataclass
class LocalModel:
    """Rule i's THEN part for one wheel: dv/dt = a_i v + b_i u (u: command in [-1, 1] beyond the
    dead zone), as in (9) with a scalar state."""
    a: float
    b: float


def blend(h: list[float], models: list[LocalModel]) -> tuple[float, float]:
    """(11)-(12): A = sum h_i A_i, B = sum h_i B_i. One pass that skips the rules not firing (at most
    two of the triangles fire): the predictor blends ~40 times a control step."""
    a = b = 0.0
    for w, m in zip(h, models):
        if w:
            a += w * m.a
            b += w * m.b
    return a, b
