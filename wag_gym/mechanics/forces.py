"""The minimum-norm contact-force problem of eq. 32.

    minimise 1/2 f_A^T f_A   subject to   G_Amu f_A = Mo q_ddot - g_o  (eq. 12),
                                          B_mu f_A >= 0                 (eq. 14, as eq. 4-7).

Two solvers, which the tests check against each other to 1e-8:

* :func:`solve_forces_closed_form` (the compiled inner loop). In the plane the feasible modes
  have ``m = 2 n_R + n_S`` in {3, 4} (eq. 34) and ``G_Amu`` has 3 rows, so the equality leaves at
  most a one-dimensional family ``f = f0 + lam n`` with ``f0`` the pseudo-inverse solution and
  ``n`` the null vector; ``|f|^2 = |f0|^2 + lam^2 |n|^2`` is minimised by the feasible ``lam``
  closest to zero, an interval clip.
* :func:`solve_forces_qp` through qpsolvers (any installed solver, default ``daqp``).
"""

from __future__ import annotations

import numpy as np
import qpsolvers
from numba import njit

from wag_gym.mechanics.linalg import cross_product_3x4, gram, matvec, rmatvec, solve_small

__all__ = [
    "solve_forces_closed_form",
    "solve_forces_qp",
    "FORCE_OK",
    "FORCE_QP_INFEASIBLE",
    "FORCE_TENSILE",
    "FORCE_FRICTION",
    "FORCE_RANK",
]

FORCE_OK, FORCE_QP_INFEASIBLE, FORCE_TENSILE, FORCE_FRICTION, FORCE_RANK = 0, 1, 2, 3, 4


@njit(cache=True, error_model="numpy")
def solve_forces_closed_form(GAmu, B, rhs, n_s, n_r):
    """Closed-form solution of eq. 32 for ``m`` in {3, 4} unknowns and 3 equations.

    Args:
        GAmu: Matrix of shape (3, m).
        B: ``B_mu`` of shape (n_s + 3 n_r, m).
        rhs: ``Mo q_ddot - g_o``, shape (3,).
        n_s: Number of sliding contacts.
        n_r: Number of rolling contacts.

    Returns:
        ``(f, status, row)``: the forces, a ``FORCE_*`` status and, on failure, the most violated
        row of ``B_mu`` (or -1).
    """
    m = GAmu.shape[1]
    tol = 1e-9 * max(1.0, np.max(np.abs(rhs)))
    if m == 3:
        f, ok = solve_small(GAmu, rhs)
        if not ok:
            return f, FORCE_RANK, -1
        c = matvec(B, f)
        worst = np.argmin(c)
        if c[worst] >= -tol:
            return f, FORCE_OK, -1
        is_normal = worst < n_s + n_r
        return f, FORCE_TENSILE if is_normal else FORCE_FRICTION, worst
    if m != 4:
        return np.zeros(m), FORCE_RANK, -1
    GGt = gram(GAmu)
    y, ok = solve_small(GGt, rhs)
    if not ok:
        return np.zeros(m), FORCE_RANK, -1
    f0 = rmatvec(GAmu, y)
    n = cross_product_3x4(GAmu)
    nn = np.sqrt(np.sum(n * n))
    if nn == 0.0:
        return f0, FORCE_RANK, -1
    n /= nn
    c0 = matvec(B, f0)
    d = matvec(B, n)
    lo = -np.inf
    hi = np.inf
    worst = -1
    for i in range(c0.shape[0]):
        if d[i] > 1e-14:
            lo = max(lo, -(c0[i] + tol) / d[i])
        elif d[i] < -1e-14:
            hi = min(hi, -(c0[i] + tol) / d[i])
        elif c0[i] < -tol:
            worst = i
    if worst >= 0 or lo > hi:
        return f0, FORCE_QP_INFEASIBLE, worst
    lam = min(max(0.0, lo), hi)
    return f0 + lam * n, FORCE_OK, -1


def solve_forces_qp(GAmu: np.ndarray, B: np.ndarray, rhs: np.ndarray, solver: str = "daqp"):
    """Solve eq. 32 with qpsolvers.

    Args:
        GAmu: Matrix of shape (3, m).
        B: ``B_mu`` of shape (rows, m).
        rhs: ``Mo q_ddot - g_o``.
        solver: A qpsolvers solver name (see ``qpsolvers.available_solvers``).

    Returns:
        The forces, or None when the QP is infeasible.
    """
    if solver not in qpsolvers.available_solvers:
        raise ValueError(
            f"unknown QP solver {solver!r}; installed: {sorted(qpsolvers.available_solvers)}"
        )
    m = GAmu.shape[1]
    return qpsolvers.solve_qp(
        P=np.eye(m), q=np.zeros(m), G=-B, h=np.zeros(B.shape[0]), A=GAmu, b=rhs, solver=solver
    )
