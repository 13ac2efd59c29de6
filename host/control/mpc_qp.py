"""The MPC's quadratic program: the wheels' speed plans over the horizon, condensed, built once and solved with OSQP.

Each wheel's discretised model v_{k+1} = A v_k + B u_k + d, with d a constant disturbance over the
horizon, gives v = phi v_0 + psi d + Gamma u for the plan u_0..u_{N-1}. The cost
sum_k (v_k - r_k)^2 + rho (u_k - u_{k-1})^2 has a Hessian that depends on the model only, so P
and the constraint matrix (the identity: bounds on u) are set up once; each step changes only
the linear term (from v_0, d, r and the last command) through OSQP's update(), and the solver
starts from the last plan shifted by one step. The wheels are stacked into one problem (one
block each): one solve per cycle instead of three.
"""
from __future__ import annotations

import numpy as np
import osqp
from scipy import sparse

_ACCEPTED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


def condensed(a_d: float, b_d: float, horizon: int):
    """(phi, psi, Gamma) of v_{1..N} = phi v_0 + psi d + Gamma u for one wheel."""
    powers = a_d ** np.arange(horizon + 1)
    phi = powers[1:]
    psi = np.cumsum(powers[:-1])
    gamma = np.zeros((horizon, horizon))
    for k in range(horizon):
        gamma[k, :k + 1] = b_d * powers[k::-1]
    return phi, psi, gamma


class SpeedPlanQp:
    """Plans `wheels` independent wheels with the same model; each solve returns the first move of
    each plan, and whether the solver converged within its budget (else the last plan, shifted)."""

    def __init__(self, a_d: float, b_d: float, horizon: int, wheels: int, u_max: float, move_weight: float,
                 max_iter: int, tolerance: float):
        self.n, self.wheels = horizon, wheels
        phi, psi, gamma = condensed(a_d, b_d, horizon)
        moves = sparse.eye(horizon) - sparse.eye(horizon, k=-1)  # D u - e_0 u_prev: the moves
        hessian = gamma.T @ gamma + move_weight * (moves.T @ moves).toarray()
        # The linear term's pieces: (1/2)x'Px + q'x with q = G'(phi v0 + psi d - r) - rho e_0 u_prev.
        self._g_phi, self._g_psi, self._gamma = gamma.T @ phi, gamma.T @ psi, gamma
        self._rho = move_weight
        p = sparse.triu(sparse.block_diag([hessian] * wheels), format="csc")
        size = horizon * wheels
        self.bound = np.full(size, u_max)
        self.solver = osqp.OSQP()
        self.solver.setup(p, np.zeros(size), sparse.eye(size, format="csc"), -self.bound, self.bound,
                          warm_starting=True, polishing=False, verbose=False, max_iter=int(max_iter),
                          eps_abs=tolerance, eps_rel=tolerance)
        self.plan = np.zeros(size)
        self.fallbacks = 0

    def reset(self) -> None:
        self.plan = np.zeros(self.n * self.wheels)

    def _linear(self, v0, d, r, u_prev) -> np.ndarray:
        refs = np.broadcast_to(np.asarray(r, dtype=float).reshape(self.wheels, -1), (self.wheels, self.n))
        q = (np.multiply.outer(np.asarray(v0, dtype=float), self._g_phi)
             + np.multiply.outer(np.asarray(d, dtype=float), self._g_psi) - refs @ self._gamma)
        q[:, 0] -= self._rho * np.asarray(u_prev, dtype=float)
        return q.ravel()

    def _shifted(self) -> np.ndarray:
        plans = self.plan.reshape(self.wheels, self.n)
        return np.hstack([plans[:, 1:], plans[:, -1:]]).ravel()

    def solve(self, v0, d, r, u_prev):
        """First moves of the wheels' plans from speeds v0, disturbances d (m/s per step), references
        r (each a number held over the horizon, or its N values at steps 1..N) and the commands
        acting before; returns (moves, converged)."""
        shifted = self._shifted()
        self.solver.update(q=self._linear(v0, d, r, u_prev))
        self.solver.warm_start(x=shifted)
        result = self.solver.solve(raise_error=False)  # a failed solve is the fallback's, below
        converged = result.info.status_val in (int(s) for s in _ACCEPTED) and result.x is not None
        if converged:
            self.plan = np.clip(result.x, -self.bound, self.bound)
        else:
            self.fallbacks += 1
            self.plan = shifted
        return [float(self.plan[i * self.n]) for i in range(self.wheels)], converged
