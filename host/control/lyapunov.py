"""P of the Lyapunov equation (17), A^T P + P A = -Q, with scipy; refuses an unstable reference model."""
from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_lyapunov


class UnstableReferenceModel(ValueError):
    pass


def lyapunov_p(a_m, q) -> np.ndarray:
    """Solves A_m^T P + P A_m = -Q. A_m must be Hurwitz and Q positive definite; then P is too."""
    a_m = np.atleast_2d(np.asarray(a_m, dtype=float))
    q = np.atleast_2d(np.asarray(q, dtype=float))
    eig = np.linalg.eigvals(a_m)
    if not np.all(eig.real < 0):
        raise UnstableReferenceModel(f"reference model A_m has eigenvalues {np.round(eig, 4).tolist()}: "
                                     "all must have negative real parts")
    if not np.all(np.linalg.eigvalsh((q + q.T) / 2) > 0):
        raise ValueError("Q must be positive definite")
    # scipy solves A X + X A^H = Q'; with A = A_m^T and Q' = -Q this is (17).
    p = solve_continuous_lyapunov(a_m.T, -q)
    return (p + p.T) / 2
