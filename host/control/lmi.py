"""PDC gains from LMIs (cvxpy): a common Lyapunov matrix for all rule pairs with a decay rate."""
from __future__ import annotations

import numpy as np


class LmiInfeasible(ValueError):
    pass


def pdc_gains(a_list, b_list, decay_rate: float, u_max: float = 1.0, x_box=(0.05, 0.3)):
    """K_j for u = sum_j h_j K_j x on the T-S model dx/dt = sum_i h_i (A_i x + B_i u).

    Conditions (Tanaka and Wang, 'Fuzzy Control Systems Design and Analysis', ch. 3): with X = P^-1 > 0 and M_j = K_j X,
      He(A_i X + B_i M_i) + 2 alpha X < 0 for every i, and
      He((A_i + A_j) X + B_i M_j + B_j M_i) + 4 alpha X <= 0 for i < j,
    plus |u| <= u_max on the ellipsoid x' X^-1 x <= 1 containing the box |x_k| <= x_box[k].
    """
    import cvxpy as cp

    n = a_list[0].shape[0]
    r = len(a_list)
    x = cp.Variable((n, n), symmetric=True)
    ms = [cp.Variable((1, n)) for _ in range(r)]
    eps = 1e-6
    cons = [x >> eps * np.eye(n)]

    def he(m):
        return m + m.T

    for i in range(r):
        cons.append(he(a_list[i] @ x + b_list[i] @ ms[i]) + 2 * decay_rate * x << -eps * np.eye(n))
        for j in range(i + 1, r):
            cons.append(he((a_list[i] + a_list[j]) @ x + b_list[i] @ ms[j] + b_list[j] @ ms[i])
                        + 4 * decay_rate * x << 0)
    for j in range(r):
        cons.append(cp.bmat([[x, ms[j].T], [ms[j], np.array([[u_max ** 2]])]]) >> 0)
    for k, half in enumerate(x_box):
        e = np.zeros((n, 1))
        e[k] = half
        cons.append(cp.bmat([[np.eye(1), e.T], [e, x]]) >> 0)
    # Largest ellipsoid (by its smallest axis) on which the input bound holds: an SDP that
    # Clarabel solves exactly.
    t = cp.Variable()
    cons.append(x >> t * np.eye(n))
    problem = cp.Problem(cp.Maximize(t), cons)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise LmiInfeasible(f"PDC LMI solver failed: {exc}") from None
    if problem.status not in ("optimal", "optimal_inaccurate"):
        raise LmiInfeasible(f"PDC LMIs infeasible for decay rate {decay_rate} ({problem.status})")
    x_val = x.value
    return [m.value @ np.linalg.inv(x_val) for m in ms], np.linalg.inv(x_val)
