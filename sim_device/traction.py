"""Small linear-algebra kernels of the traction solve: a 3x3 inverse and the exact Coulomb fallback."""
from __future__ import annotations

from typing import Sequence

Vec3 = tuple[float, float, float]


def inverse3(a: Sequence[float]) -> tuple[float, ...]:
    """Inverse of a 3x3 matrix given row-major."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    c0, c1, c2 = a4 * a8 - a5 * a7, a5 * a6 - a3 * a8, a3 * a7 - a4 * a6
    det = a0 * c0 + a1 * c1 + a2 * c2
    return (c0 / det, (a2 * a7 - a1 * a8) / det, (a1 * a5 - a2 * a4) / det,
            c1 / det, (a0 * a8 - a2 * a6) / det, (a2 * a3 - a0 * a5) / det,
            c2 / det, (a1 * a6 - a0 * a7) / det, (a0 * a4 - a1 * a3) / det)


def _mul(m: Sequence[float], v: Sequence[float]) -> Vec3:
    return (m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
            m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2])


def solve_clamped(free_inverse: Sequence[float], rhs: Sequence[float], rows: Sequence[Vec3],
                  surface: Sequence[float], stiffness: float, limits: Sequence[float],
                  tolerance_n: float = 1e-9, max_sweeps: int = 500) -> tuple[Vec3, list[float]]:
    """Velocity and wheel forces solving F_i = clamp(k (surface_i - J_i v), +-limit_i) exactly.

    free_inverse is (M/dt + roller terms)^-1, the system without traction; then
    v = v_free + P J^T F and the forces minimise the strictly convex box-constrained quadratic
    1/2 F^T (J P J^T + I/k) F - s0^T F, so projected Gauss-Seidel converges to the unique answer.
    The plant uses this only when the active-set iteration cycles between wheel splits.
    """
    v_free = _mul(free_inverse, rhs)
    push = [_mul(free_inverse, row) for row in rows]  # P J_i^T: the velocity a unit force gives
    w = [[sum(rows[i][c] * push[j][c] for c in range(3)) for j in range(3)] for i in range(3)]
    s0 = [surface[i] - sum(rows[i][c] * v_free[c] for c in range(3)) for i in range(3)]
    force = [0.0, 0.0, 0.0]
    for _ in range(max_sweeps):
        change = 0.0
        for i in range(3):
            slip = s0[i] - sum(w[i][j] * force[j] for j in range(3) if j != i)
            new = stiffness * slip / (1.0 + stiffness * w[i][i])
            new = max(-limits[i], min(limits[i], new))
            change = max(change, abs(new - force[i]))
            force[i] = new
        if change < tolerance_n:
            break
    velocity = tuple(v_free[c] + sum(push[j][c] * force[j] for j in range(3)) for c in range(3))
    return velocity, force
